"""Verified outcomes: each rule with a staged failure (the test moves or drops the object while
the action runs, or makes the release late). The engine must report ``outcome_mismatch`` with
a message that names the object, keep its state consistent with what the grippers hold, and
record the truth in the history."""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pytest

from sati.engine import Session, State
from sati.engine.poses import Pose, rotation_matrix
from testsupport import perceived, true_xy_yaw


def free_spot(session: Session, avoid: tuple[float, float] = (0.46, 0.36)) -> tuple[float, float]:
    """The point of a grid on the table farthest from every perceived object and from ``avoid``."""
    points = [(0.45 + 0.05 * i, -0.35 + 0.05 * j) for i in range(9) for j in range(15)]
    taken = [o.position[:2] for o in session.objects()] + [avoid]
    return max(points, key=lambda p: min(math.dist(p, q) for q in taken))


@contextmanager
def during(session: Session, phase: str, do: Callable[[], None], *, every: bool = False) -> Iterator[None]:
    """Calls ``do`` from the engine's thread when the running action reports ``phase``: once, or
    ``every`` time (a closed-loop action that pushes again must meet the failure each time)."""
    done = []

    def on_event(event) -> None:
        if event.kind == "progress" and event.data["phase"] == phase and (every or not done):
            done.append(True)
            do()

    unsubscribe = session.subscribe(on_event)
    try:
        yield
    finally:
        unsubscribe()
    assert done, f"the action never reached its {phase} phase"


def teleport(session: Session, sim_name: str, xy: tuple[float, float]) -> Callable[[], None]:
    """Puts an object (ground truth) upright at xy on the table: the staged failure."""
    def do() -> None:
        height = session.sim.object_info(sim_name).size[2]
        session.sim.set_object_pose(sim_name, (xy[0], xy[1], 0.75 + height / 2 + 0.002), (0, 0, 0, 1))
    return do


def assert_mismatch(result, name: str) -> None:
    assert not result.ok, "the staged failure was reported as a success"
    assert result.error.code == "outcome_mismatch", result.error
    assert name in result.error.message, result.error.message


def test_an_object_moved_after_the_release_fails_the_place(ready: Session) -> None:
    box = perceived(ready, "red_box")
    assert ready.pick(box.id).ok
    spot = free_spot(ready)
    with during(ready, "retreat", teleport(ready, "red_box", spot)):
        result = ready.place(0.46, 0.36, 0.5)
    assert_mismatch(result, box.name)
    seen = [(o.name, [round(v, 2) for v in o.position]) for o in ready.objects()]
    assert "cm from the place target" in result.error.message, (result.error.message, spot, seen)
    assert ready.state == State.READY and ready.held is None
    nearest = min(ready.objects(), key=lambda o: math.dist(o.position[:2], spot))
    assert math.dist(nearest.position[:2], spot) < 0.02, "the world model must take what was seen"
    assert ready.history[-1].action == "place" and not ready.history[-1].result.ok


def test_an_object_dropped_during_the_lift_fails_the_pick(ready: Session) -> None:
    box = perceived(ready, "yellow_box")
    with during(ready, "return", teleport(ready, "yellow_box", free_spot(ready))):
        result = ready.pick(box.id)
    assert_mismatch(result, box.name)
    assert ready.state == State.READY and ready.held is None
    assert not ready.sim.is_held("yellow_box")


def test_a_push_that_did_not_move_the_object_fails(ready: Session) -> None:
    box = perceived(ready, "blue_box")
    start = true_xy_yaw(ready, "blue_box")[:2]
    with during(ready, "retreat", teleport(ready, "blue_box", start), every=True):  # the box never moves
        result = ready.push(box.id, box.position[0] + 0.10, box.position[1] - 0.04)
    assert_mismatch(result, box.name)
    assert "asked for" in result.error.message or "from the push target" in result.error.message


def test_an_object_knocked_off_its_base_fails_the_stack(ready: Session) -> None:
    base = perceived(ready, "blue_box")
    cube = perceived(ready, "cyan_cube")
    assert ready.pick(cube.id).ok
    with during(ready, "retreat", teleport(ready, "cyan_cube", free_spot(ready))):
        result = ready.stack(base.id)
    assert_mismatch(result, cube.name)
    assert base.name in result.error.message


def test_a_tool_push_whose_target_slid_back_fails(ready: Session) -> None:
    stick = perceived(ready, "orange_stick")
    target = perceived(ready, "purple_box")
    assert ready.pick(stick.id).ok
    start = true_xy_yaw(ready, "purple_box")[:2]
    with during(ready, "retreat", teleport(ready, "purple_box", start), every=True):  # it slides back each time
        result = ready.use_as_tool(target.id, start[0] + 0.12, start[1])
    assert_mismatch(result, target.name)
    assert ready.state == State.TOOLED and ready.sim.is_held("orange_stick")


def test_an_undo_whose_object_was_moved_fails(ready: Session) -> None:
    box = perceived(ready, "red_box")
    assert ready.pick(box.id).ok
    with during(ready, "retreat", teleport(ready, "red_box", free_spot(ready))):
        result = ready.undo()
    assert_mismatch(result, box.name)
    assert ready.state == State.READY


def test_a_late_release_never_carries_the_object_off(ready: Session) -> None:
    box = perceived(ready, "red_box")
    assert ready.pick(box.id).ok
    params = ready.sim.params
    # The fingers get only 50 ms per opening command: the release finishes late.
    ready.sim.params = dataclasses.replace(params, gripper=dataclasses.replace(params.gripper, timeout=0.05))
    try:
        result = ready.place(0.46, 0.36, 0.5)
    finally:
        ready.sim.params = params
    (x, y, z), _ = ready.sim.object_pose("red_box")
    resting = 0.75 + ready.sim.object_info("red_box").size[2] / 2
    assert abs(z - resting) < 0.01, f"the box was carried off (z = {z:.3f})"
    if result.ok:
        assert math.dist((x, y), (0.46, 0.36)) <= 0.02
    else:
        assert result.error.code in ("gripper_not_open", "outcome_mismatch"), result.error
        assert box.name in result.error.message or "gripper" in result.error.message


def true_tilt_in_hand(session: Session, name: str, side: str) -> float:
    """The angle between the object's axis and the hand's (ground truth, deg)."""
    hand = rotation_matrix(session.sim.link_pose(f"{side}_hand")[1])
    obj = rotation_matrix(session.sim.object_pose(name)[1])
    return math.degrees(math.acos(min(1.0, abs(float(hand[:, 2] @ obj[:, 2])))))


def swivel(session: Session, name: str, degrees: float):
    """Turns the held object about the line between the fingers (the hand's y axis through the
    tool point) and fixes it there: a cylinder that swivelled in the grasp."""
    def do() -> None:
        side = next(s for s in ("left", "right") if session.sim.held_object(s) == name)
        position, orientation = session.sim.link_pose(f"{side}_hand")
        hand = Pose(tuple(position), tuple(orientation))
        half = math.radians(degrees) / 2
        turn = hand * Pose((0.0, 0.0, 0.0), (0.0, math.sin(half), 0.0, math.cos(half))) * hand.inverse()
        now = turn * Pose(*(tuple(v) for v in session.sim.object_pose(name)))
        session.sim.set_held_pose(name, now.position, now.orientation)
    return do


@pytest.mark.parametrize("degrees", [40.0, -40.0])
def test_a_cylinder_that_swivelled_in_the_grasp_fails_the_pick(ready: Session, degrees: float) -> None:
    cylinder = perceived(ready, "green_cylinder")
    with during(ready, "lift", swivel(ready, "green_cylinder", degrees)):
        result = ready.pick(cylinder.id)
    assert_mismatch(result, cylinder.name)
    assert "tilted" in result.error.message and "in the hand" in result.error.message, result.error.message
    side = ready.motion.holding()[0]
    assert abs(true_tilt_in_hand(ready, "green_cylinder", side) - abs(degrees)) < 5, "the staging did not hold"
    # Kept in the hand and reported: the state follows what the gripper holds.
    hand = ready.sim.link_pose(f"{side}_hand")[0]
    assert ready.state == State.TOOLED and ready.robot.gripper_width(side) > 0.03
    assert math.dist(ready.sim.object_pose("green_cylinder")[0], hand) < 0.08, "the cylinder left the hand"
    assert ready.held is not None and ready.held.id == cylinder.id
    assert ready.history[-1].action == "pick" and not ready.history[-1].result.ok


@pytest.mark.parametrize("name", ["cyan_cube", "red_box", "orange_stick", "green_cylinder"])
def test_a_normal_pick_is_judged_upright(ready: Session, name: str, caplog: pytest.LogCaptureFixture) -> None:
    obj = perceived(ready, name)
    with caplog.at_level(logging.DEBUG, logger="sati.engine"):
        result = ready.pick(obj.id)
    assert result.ok, result.error
    judged = [r.getMessage() for r in caplog.records if "in the" in r.getMessage() and "hand: turned" in r.getMessage()]
    assert judged, "the tilt in the hand was not judged from the camera"
    turned = float(judged[-1].split("turned ")[1].split(" deg")[0])
    assert abs(turned) <= math.degrees(ready.params.verify.held_tilt), judged[-1]
    side = ready.motion.holding()[0]
    # The bench's judge (ground truth, same tolerance) agrees that it stands in the hand.
    assert true_tilt_in_hand(ready, name, side) <= math.degrees(ready.params.verify.held_tilt)
