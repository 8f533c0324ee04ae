"""The session log: one session per header (a reused path keeps the sessions apart), refused
commands recorded, strict JSON only."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sati.engine.session_log import LogError, SessionLog, read_log, read_sessions


def _strict(line: str) -> dict:
    def refuse(constant: str) -> None:
        raise ValueError(f"non-standard JSON constant {constant}")
    return json.loads(line, parse_constant=refuse)


def test_a_reused_path_keeps_each_session_apart(tmp_path: Path) -> None:
    path = tmp_path / "s.jsonl"
    first = SessionLog(path, {"scene": "default", "seed": 1})
    first.write("command", action="pick", args={"id": "obj-1"})
    first.close()
    second = SessionLog(path, {"scene": "far_reach", "seed": 2})
    second.write("command", action="push", args={"id": "obj-2", "x": math.nan, "y": math.inf})
    second.write("refused", action="push", args={"id": "obj-2", "x": -math.inf}, error={"code": "invalid_argument"})
    second.write("reset", scene="far_reach")
    second.close()
    for line in path.read_text().splitlines():
        _strict(line)
    sessions = read_sessions(path)
    assert [h["seed"] for h, _ in sessions] == [1, 2]
    assert sessions[0][1] == [{"action": "pick", "args": {"id": "obj-1"}}]
    header, commands = read_log(path)
    assert header["scene"] == "far_reach"
    assert commands == [{"action": "push", "args": {"id": "obj-2", "x": "NaN", "y": "Infinity"}},
                        {"action": "reset_scene", "args": {}}]
    assert read_log(path, 0)[0]["seed"] == 1
    with pytest.raises(LogError, match="there is no session 5; the file has 2"):
        read_log(path, 5)


def test_lines_before_a_header_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.jsonl"
    path.write_text('{"kind": "command", "action": "pick", "args": {}}\n')
    with pytest.raises(LogError, match="bad.jsonl:1: a command line before any session header line"):
        read_log(path)
