"""``sati demo`` and ``sati replay``, as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def sati(*args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sati.cli.main", *args], capture_output=True, text=True,
                          timeout=timeout, check=False)


def test_demo_runs_every_action_and_each_step_succeeds(tmp_path: Path) -> None:
    log = tmp_path / "demo.jsonl"
    result = sati("demo", "--seed", "0", "--log", str(log))
    assert result.returncode == 0, result.stdout + result.stderr
    lines = [line for line in result.stdout.splitlines() if line[:3].strip().rstrip(".").isdigit()]
    assert len(lines) == 10
    assert all(" ok " in line for line in lines), result.stdout
    for action in ("pick", "place", "stack", "push", "use it", "undo"):
        assert any(action in line for line in lines)
    assert "all steps succeeded" in result.stdout
    entries = [json.loads(line) for line in log.read_text().splitlines()]
    assert entries[0]["kind"] == "session" and entries[0]["seed"] == 0
    assert sum(e["kind"] == "command" for e in entries) == 9

    replay = sati("replay", str(log))
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert replay.stdout.count(": ok") == 9, replay.stdout


def test_replay_refuses_a_file_that_is_not_a_session_log(tmp_path: Path) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{not json\n")
    result = sati("replay", str(bad))
    assert result.returncode == 2
    assert "bad.jsonl:1: not a JSON line" in result.stdout
    missing = sati("replay", str(tmp_path / "missing.jsonl"))
    assert missing.returncode == 2 and "cannot read session log" in missing.stdout
