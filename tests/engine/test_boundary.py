"""Refusals at the boundary: Session.start parses and checks the arguments before the state
becomes executing. Each refusal has its exact code, comes within 50 ms (the issue asks for
it), and makes no motion and no re-perception."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from sati.engine import Session, State
from sati.engine.session_log import SessionLog
from testsupport import perceived

#: The issue's bound on a refusal (s).
REFUSAL_S = 0.05


def refuse(session: Session, action: str, **args: Any) -> tuple[str, str]:
    """Starts an action that must be refused; returns (code, message) after checking the path.

    The time is the best of three tries: the bound is on the engine's path, and this machine
    is shared with compilers that may preempt any single try."""
    events = []
    unsubscribe = session.subscribe(events.append)
    joints = session.joint_state()
    state = session.state
    elapsed = []
    try:
        for _ in range(3):
            start = time.monotonic()
            result = session.start(action, **args).result(timeout=1.0)
            elapsed.append(time.monotonic() - start)
            assert not result.ok, f"{action} {args} was not refused"
    finally:
        unsubscribe()
    assert min(elapsed) <= REFUSAL_S, f"the refusal took {min(elapsed) * 1000:.0f} ms"
    assert session.state == state
    assert not any(e.kind in ("objects", "state", "progress", "action_started") for e in events), \
        "a refusal must not perceive, move or change the state"
    assert max(abs(joints[k] - v) for k, v in session.joint_state().items()) < 1e-6
    assert "\n" not in result.error.message and len(result.error.message) < 200, result.error.message
    return result.error.code, result.error.message


@pytest.fixture(scope="module")
def tooled(session: Session) -> Iterator[Session]:
    """The shared session holding the orange stick."""
    if session.state != State.READY or session.history:
        session.reset_scene()
    stick = perceived(session, "orange_stick")
    assert session.pick(stick.id).ok
    yield session
    session.reset_scene()


def test_unknown_id_wrong_state_and_bad_numbers_in_ready(ready: Session) -> None:
    box = perceived(ready, "red_box")
    code, message = refuse(ready, "pick", id="obj-999")
    assert code == "not_found" and "obj-999" in message and box.name in message
    code, message = refuse(ready, "place", x=0.5, y=0.0, yaw=0.0)
    assert code == "invalid_state" and message.startswith("cannot place while ready")
    for bad in (math.nan, math.inf, -math.inf, "0.5", True, None, [0.5]):
        code, message = refuse(ready, "push", id=box.id, x=bad, y=0.0)
        assert code == "invalid_argument", (bad, code, message)
        assert message.startswith("x must be a finite number") or message == "push needs x", message
    code, message = refuse(ready, "push", id=box.id, x=1e308, y=0.0)
    assert code == "target_off_table" and "0000000" not in message and len(message) < 120, message
    code, message = refuse(ready, "push", id=box.id, x=box.position[0], y=3.0)
    assert code == "target_off_table" and box.name in message
    code, message = refuse(ready, "pick", id=42)
    assert code == "invalid_argument" and message == "id must be an object id, got 42"
    code, message = refuse(ready, "pick", id=box.id, speed=3)
    assert code == "invalid_argument" and "speed" in message
    code, message = refuse(ready, "undo")
    assert code == "nothing_to_undo"


def test_numbers_in_messages_are_short(ready: Session) -> None:
    box = perceived(ready, "red_box")
    _, message = refuse(ready, "push", id=box.id, x=1e300 * 1e300, y=0.0)
    assert "inf" in message, message
    _, message = refuse(ready, "push", id=box.id, x=float(10 ** 200), y=0.0)
    assert len(message) < 120 and "00000000000" not in message, message


def test_the_held_object_cannot_be_its_own_target(tooled: Session) -> None:
    held = tooled.held
    assert held is not None
    other = perceived(tooled, "purple_box")
    code, message = refuse(tooled, "stack", on_id=held.id)
    assert code == "invalid_target" and message == f"{held.name} cannot be stacked on itself"
    code, message = refuse(tooled, "use_as_tool", target_id=held.id, x=0.5, y=0.0)
    assert code == "invalid_target" and message.startswith(f"{held.name} cannot push itself")
    for bad in (2, -1, "1", True, 0.5, math.nan):
        code, message = refuse(tooled, "stack", on_id=other.id, orientation=bad)
        assert code == "invalid_argument" and message.startswith("orientation must be 0"), (bad, message)
    code, _ = refuse(tooled, "place", x=0.5, y=-3.0, yaw=0.0)
    assert code == "target_off_table"
    code, message = refuse(tooled, "place", x=other.position[0], y=other.position[1], yaw=math.pi / 2)
    assert code == "target_occupied" and other.name in message
    code, _ = refuse(tooled, "place", x=0.5, y=0.0, yaw=math.inf)
    assert code == "invalid_argument"
    code, _ = refuse(tooled, "pick", id=other.id)
    assert code == "invalid_state"
    code, _ = refuse(tooled, "use_as_tool", target_id=other.id, x=other.position[0], y=9.0)
    assert code == "target_off_table"
    assert tooled.state == State.TOOLED and tooled.sim.is_held("orange_stick")


def test_refused_commands_are_in_the_session_log(ready: Session, tmp_path: Path) -> None:
    path = tmp_path / "refusals.jsonl"
    previous, ready.log = ready.log, SessionLog(path, {"scene": "default", "seed": 0})
    try:
        refuse(ready, "pick", id="obj-999")
        refuse(ready, "push", id="obj-1", x=math.nan, y=0.0)
    finally:
        ready.log.close()
        ready.log = previous
    entries = [json.loads(line) for line in path.read_text().splitlines()]
    refused = [e for e in entries if e["kind"] == "refused"]
    assert [e["error"]["code"] for e in refused][::3] == ["not_found", "invalid_argument"]
    assert refused[-1]["args"]["x"] == "NaN"
