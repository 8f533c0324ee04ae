"""The paper's action repertoire on the simulated robot (real core, real physics, headless)."""

from __future__ import annotations

import math

import pytest

from sati.bench.action_judge import true_pose
from sati.engine import Session, State
from testsupport import perceived, true_xy_yaw, yaw_error


def test_pick_then_place_moves_the_object_to_the_target(ready: Session) -> None:
    box = perceived(ready, "red_box")
    result = ready.pick(box.id)
    assert result.ok, result.error
    assert ready.state == State.TOOLED
    assert ready.sim.is_held("red_box")
    target = (0.46, 0.36, 0.5)
    result = ready.place(*target)
    assert result.ok, result.error
    assert ready.state == State.READY
    x, y, yaw = true_xy_yaw(ready, "red_box")
    assert math.dist((x, y), target[:2]) <= 0.02
    assert yaw_error(yaw, target[2], math.pi / 2) <= math.radians(10)  # a cube: 90° symmetric


def test_undo_after_pick_puts_the_object_back(ready: Session) -> None:
    start = true_xy_yaw(ready, "yellow_box")
    box = perceived(ready, "yellow_box")
    assert ready.pick(box.id).ok
    result = ready.undo()
    assert result.ok, result.error
    assert ready.state == State.READY
    x, y, _ = true_xy_yaw(ready, "yellow_box")
    assert math.dist((x, y), start[:2]) <= 0.02
    assert not ready.sim.is_held("yellow_box")


def test_push_moves_the_object_to_the_target(ready: Session) -> None:
    box = perceived(ready, "blue_box")
    target = (box.position[0] + 0.10, box.position[1] - 0.04)
    result = ready.push(box.id, *target)
    assert result.ok, result.error
    assert ready.state == State.READY
    x, y, _ = true_xy_yaw(ready, "blue_box")
    assert math.dist((x, y), target) <= 0.03


def test_stack_in_both_orientations(ready: Session) -> None:
    base = perceived(ready, "blue_box")
    cube = perceived(ready, "cyan_cube")
    base_top = ready.sim.object_pose("blue_box")[0][2] + ready.sim.object_info("blue_box").size[2] / 2
    cube_half = ready.sim.object_info("cyan_cube").size[2] / 2
    for orientation in (0, 1):
        assert ready.pick(cube.id).ok
        result = ready.stack(base.id, orientation=orientation)
        assert result.ok, result.error
        assert ready.state == State.READY
        (x, y, z), _ = ready.sim.object_pose("cyan_cube")
        bx, by, _ = true_xy_yaw(ready, "blue_box")
        # Resting on it: the centre well inside the base's 6 cm footprint, at the base's top.
        assert math.dist((x, y), (bx, by)) <= 0.025, f"{math.dist((x, y), (bx, by)):.3f} m off the blue box's centre"
        assert abs(z - (base_top + cube_half)) <= 0.01, f"resting at z={z:.3f}, expected {base_top + cube_half:.3f}"
        cube = ready.object(cube.id)  # the id is stable; seen from above the stack is one cluster


def test_use_as_tool_pushes_the_target_or_says_how_far_it_got(ready: Session) -> None:
    stick = perceived(ready, "orange_stick")
    target_obj = perceived(ready, "purple_box")
    assert ready.pick(stick.id).ok
    start = true_xy_yaw(ready, "purple_box")[:2]
    goal = (start[0] + 0.12, start[1])
    result = ready.use_as_tool(target_obj.id, *goal)
    assert ready.state == State.TOOLED
    end = true_xy_yaw(ready, "purple_box")[:2]
    moved_along = (end[0] - start[0]) * (goal[0] - start[0]) / math.dist(start, goal) ** 2
    truly = moved_along >= 0.8 and math.dist(end, goal) <= 0.03
    # The engine's claim must be the truth (ground truth, the same tolerances, 1 cm of slack
    # for what the camera sees): a success that is not one is the worst defect.
    if result.ok:
        assert moved_along >= 0.75 and math.dist(end, goal) <= 0.04, f"false success: moved {moved_along:.0%}"
    else:
        assert result.error.code == "outcome_mismatch" and target_obj.name in result.error.message, result.error
        assert not (moved_along >= 0.85 and math.dist(end, goal) <= 0.02), f"false failure: {moved_along:.0%}"
    assert moved_along >= 0.3 or not truly, f"moved only {moved_along:.0%} of the commanded distance"


def test_left_arm_serves_the_left_and_right_arm_the_right(ready: Session) -> None:
    left = perceived(ready, "green_cylinder")
    assert left.position[1] > 0
    result = ready.pick(left.id)
    assert result.ok and result.arm == "left", result
    assert ready.undo().ok
    right = perceived(ready, "yellow_box")
    assert right.position[1] < 0
    result = ready.pick(right.id)
    assert result.ok and result.arm == "right", result
    assert ready.undo().ok


def test_a_cylinder_placed_stands_upright(ready: Session) -> None:
    cylinder = perceived(ready, "green_cylinder")
    assert ready.pick(cylinder.id).ok
    result = ready.place(0.50, 0.36, 0.0)
    assert result.ok, result.error
    truth = true_pose(ready.sim, "green_cylinder")
    x, y, tilt = truth.x, truth.y, math.degrees(truth.tilt)
    assert tilt < 10, f"the cylinder is tilted {tilt:.0f}° (it swivelled in the grasp)"
    assert math.dist((x, y), (0.50, 0.36)) <= 0.02


def test_undo_of_use_as_tool_returns_the_target_within_2_cm(ready: Session) -> None:
    stick = perceived(ready, "orange_stick")
    target = perceived(ready, "purple_box")
    start = true_xy_yaw(ready, "purple_box")[:2]
    assert ready.pick(stick.id).ok
    result = ready.use_as_tool(target.id, start[0] + 0.12, start[1])
    if not result.ok:
        pytest.skip(f"the tool push itself did not reach its target ({result.error.message})")
    result = ready.undo()
    end = true_xy_yaw(ready, "purple_box")[:2]
    if result.ok:
        assert math.dist(end, start) <= 0.02, f"false success: {math.dist(end, start) * 100:.1f} cm from its start"
    else:
        assert result.error.code in ("outcome_mismatch", "blocked"), result.error
    assert ready.state == State.TOOLED
