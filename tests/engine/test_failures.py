"""Failures, interruptions and reverts: clear errors, nothing moved, consistent state."""

from __future__ import annotations

import math
import os
import signal
import threading

from sati.engine import Session, State
from testsupport import core_processes, perceived, true_xy_yaw, wait_until


def poses(session: Session) -> dict[str, tuple[float, float, float]]:
    return {name: true_xy_yaw(session, name) for name in session.sim.object_names()}


def test_out_of_reach_target_is_refused_and_nothing_moves(ready: Session) -> None:
    box = perceived(ready, "red_box")
    assert ready.pick(box.id).ok
    joints_before = ready.joint_state()
    before = poses(ready)
    events = []
    unsubscribe = ready.subscribe(events.append)
    try:
        result = ready.place(0.82, -0.38, 0.0)  # on the table, beyond the arm's reach
    finally:
        unsubscribe()
    assert not result.ok
    assert result.error is not None and result.error.code in ("unreachable", "timeout", "goal_in_collision")
    assert "reach" in result.error.message or "cannot move" in result.error.message, result.error.message
    assert ready.state == State.TOOLED, "the state must stay as it was"
    assert ready.sim.is_held("red_box")
    after = poses(ready)
    for name, (x, y, _) in before.items():
        if name != "red_box":
            assert math.dist((x, y), after[name][:2]) < 0.005, f"{name} moved"
    assert max(abs(joints_before[k] - v) for k, v in ready.joint_state().items() if "finger" not in k) < 0.02
    assert any(e.kind == "error" and e.data["message"] == result.error.message for e in events)


def test_place_on_another_object_is_refused(ready: Session) -> None:
    box = perceived(ready, "red_box")
    other = perceived(ready, "cyan_cube")
    assert ready.pick(box.id).ok
    result = ready.place(other.position[0], other.position[1], 0.0)
    assert not result.ok
    assert result.error.code == "target_occupied"
    assert result.error.message == f"place target overlaps {other.name}"
    assert ready.state == State.TOOLED


def test_undo_during_place_stops_it_and_keeps_the_object(ready: Session) -> None:
    box = perceived(ready, "red_box")
    assert ready.pick(box.id).ok
    moving = threading.Event()
    unsubscribe = ready.subscribe(
        lambda e: moving.set() if e.kind == "progress" and e.data["phase"] == "approach" and e.data["fraction"] > 0.05 else None)
    try:
        handle = ready.start("place", x=0.45, y=0.36, yaw=0.0)
        assert moving.wait(60), "the place never started moving"
        result = ready.undo()
    finally:
        unsubscribe()
    assert handle.done()
    assert not result.ok and result.error.code == "undone", result
    assert ready.state == State.TOOLED
    assert ready.sim.is_held("red_box"), "the object must still be held after undoing the place"
    assert ready.held is not None and ready.held.id == box.id


def test_core_killed_mid_action_reports_and_recovers(ready: Session) -> None:
    box = perceived(ready, "purple_box")
    moving = threading.Event()
    unsubscribe = ready.subscribe(
        lambda e: moving.set() if e.kind == "progress" and e.data["fraction"] > 0.05 else None)
    try:
        handle = ready.start("pick", id=box.id)
        assert moving.wait(60)
        os.kill(ready.core.pid, signal.SIGKILL)
        result = handle.result(timeout=120)
    finally:
        unsubscribe()
    assert not result.ok
    assert result.error.code == "core_died", result.error
    assert ready.state == State.READY
    journal = "\n".join(f"{e.kind}: {e.data.get('message', '')}" for e in ready.events.backlog()[-30:]
                        if e.kind in ("log", "error"))
    ready_joints = ready.sim.ready_positions()
    assert max(abs(ready.joint_state()[k] - v) for k, v in ready_joints.items()) < 0.05, (
        f"the robot did not return to ready:\n{journal}")
    again = perceived(ready, "purple_box")
    result = ready.pick(again.id)
    assert result.ok, result.error
    assert ready.state == State.TOOLED


def test_actions_invalid_in_the_state_are_refused_with_a_reason(ready: Session) -> None:
    result = ready.place(0.5, 0.0, 0.0)
    assert not result.ok and result.error.code == "invalid_state"
    assert "cannot place while ready" in result.error.message
    result = ready.pick("obj-999")
    assert not result.ok and result.error.code == "not_found"
    assert ready.state == State.READY


def test_an_object_beyond_both_arms_is_refused_with_the_reason() -> None:
    with Session(scene="far_reach", seed=0) as s:
        far = perceived(s, "far_box")
        near = perceived(s, "near_box")
        ok, reason = s.feasibility("pick", id=far.id)
        assert not ok
        assert reason == f"{far.name} is out of reach of both arms"
        assert s.feasibility("pick", id=near.id) == (True, "left arm")
        joints = s.joint_state()
        result = s.pick(far.id)
        assert not result.ok and result.error.code == "unreachable"
        assert result.error.message == f"{far.name} is out of reach of both arms"
        assert s.state == State.READY
        assert max(abs(joints[k] - v) for k, v in s.joint_state().items() if "finger" not in k) < 0.02
        assert math.dist(true_xy_yaw(s, "far_box")[:2], (1.12, -0.05)) < 0.005


def test_push_feasibility_checks_the_reach_of_the_push() -> None:
    with Session(scene="far_reach", seed=0) as s:
        far = perceived(s, "far_box")
        near = perceived(s, "near_box")
        ok, reason = s.feasibility("push", id=far.id, x=0.90, y=-0.05)
        assert not ok
        assert reason == f"{far.name} cannot be pushed to (0.90, -0.05): out of reach of both arms"
        assert s.feasibility("push", id=near.id, x=0.55, y=0.20)[0]


def test_a_core_killed_while_idle_is_restarted_before_the_next_action(ready: Session) -> None:
    box = perceived(ready, "purple_box")
    pid = ready.core.pid
    os.kill(pid, signal.SIGKILL)
    assert wait_until(lambda: pid not in core_processes(), timeout=10), "the core did not die"
    result = ready.pick(box.id)
    assert result.ok, result.error
    assert ready.core.pid != pid
    assert ready.state == State.TOOLED
    assert any(e.kind == "log" and "restarted" in e.data["message"] for e in ready.events.backlog())
