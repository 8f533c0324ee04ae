"""Stop while holding (issue 12, item 16): the motion stops, then the arm goes back to ready on
its own, keeping the object it holds (state tooled), judged by the simulator's joints and its
contact-based "is held". Paced at wall-clock speed so that Stop lands mid-motion."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest

from sati.engine import Session, State
from testsupport import perceived

#: The arms are back at their ready joint positions within this (rad).
READY_TOL_RAD = 0.05


@pytest.fixture(scope="module")
def session() -> Iterator[Session]:
    with Session(scene="default", headless=True, seed=0, realtime=True) as s:
        s.motion.speed_scaling = 0.3  # long enough motions to stop one in its middle
        yield s


@pytest.fixture()
def ready(session: Session) -> Session:
    if session.state != State.READY or session.history:
        session.reset_scene()
    return session


def _stop_in_phase(s: Session, action: str, phase: str, **args) -> object:
    """Starts ``action``, presses Stop once its progress reports ``phase``; returns the result."""
    reached = threading.Event()
    unsubscribe = s.subscribe(lambda e: reached.set() if e.kind == "progress" and e.data.get("phase") == phase
                              else None)
    try:
        handle = s.start(action, **args)
        assert reached.wait(120), f"{action} never reached {phase}"
        s.stop()
        return handle.result(120)
    finally:
        unsubscribe()


def _at_ready(s: Session) -> float:
    now = s.sim.joint_state()
    return max(abs(now[k] - v) for side in ("left", "right") for k, v in s.sim.ready_positions(side).items())


def test_stop_while_lifting_a_picked_object_returns_to_ready_holding_it(ready: Session) -> None:
    box = perceived(ready, "red_box")
    result = _stop_in_phase(ready, "pick", "lift", id=box.id)
    assert not result.ok and result.error.code == "interrupted", result
    assert _at_ready(ready) < READY_TOL_RAD, "the arm was left where it stopped"
    assert ready.state == State.TOOLED and ready.held is not None and ready.held.id == box.id
    assert ready.sim.is_held("red_box")


def test_stop_during_a_tool_push_returns_to_ready_keeping_the_tool(ready: Session) -> None:
    stick = perceived(ready, "orange_stick")
    assert ready.pick(stick.id).ok
    target = perceived(ready, "blue_box")
    result = _stop_in_phase(ready, "use_as_tool", "push", target_id=target.id, x=0.58, y=-0.15)
    assert not result.ok and result.error.code == "interrupted", result
    assert _at_ready(ready) < READY_TOL_RAD, "the arm was left stretched out"
    assert ready.state == State.TOOLED and ready.sim.is_held("orange_stick")
