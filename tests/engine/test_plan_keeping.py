"""Honest feasibility: the verdict's plan is kept and run on Confirm when nothing changed since
(sati.engine.plan_cache), judged by the simulator's true poses."""

from __future__ import annotations

import math

from sati.engine import Session, State
from sati.engine.plan_cache import Fingerprint, structured
from testsupport import perceived, true_xy_yaw


def test_a_confirmed_verdict_runs_the_plan_it_was_made_from(ready: Session) -> None:
    box = perceived(ready, "red_box")
    verdict = ready.check_plan("pick", id=box.id)
    assert verdict.ok and verdict.plan_id, verdict
    served = ready.plans.served
    result = ready.start("pick", plan=verdict.plan_id, id=box.id).result(120)
    assert result.ok, result.error
    assert ready.plans.served == served + 1  # the kept trajectory ran, not a new plan
    assert ready.plans.served_plan == verdict.plan_id
    assert ready.state == State.TOOLED and ready.sim.is_held("red_box")


def test_a_verdict_made_before_the_world_changed_is_planned_again(ready: Session) -> None:
    box = perceived(ready, "red_box")
    verdict = ready.check_plan("pick", id=box.id)
    assert verdict.ok, verdict
    (x, y, z), q = ready.sim.object_pose("red_box")
    ready.sim.set_object_pose("red_box", (x - 0.04, y + 0.03, z), q)
    ready.perceive()
    moved = perceived(ready, "red_box")
    result = ready.start("pick", plan=verdict.plan_id, id=moved.id).result(120)
    assert result.ok, result.error
    # the old plan reached for where the box was: a fresh verdict was planned and run
    assert ready.plans.served_plan not in (None, verdict.plan_id)
    assert ready.sim.is_held("red_box")


def test_a_blocked_grasp_names_the_robot_part_and_the_obstacle(ready: Session) -> None:
    (x, y, _), _ = ready.sim.object_pose("red_box")
    (_, _, cz), cq = ready.sim.object_pose("cyan_cube")
    ready.sim.set_object_pose("cyan_cube", (x, y + 0.065, cz), cq)  # where a finger goes down
    ready.perceive()
    box, cube = perceived(ready, "red_box"), perceived(ready, "cyan_cube")
    before = {n: true_xy_yaw(ready, n) for n in ("red_box", "cyan_cube")}
    verdict = ready.check_plan("pick", id=box.id)
    assert not verdict.ok and cube.name in verdict.reason, verdict
    robot = {p["a"] for p in verdict.collisions if p["b"] == cube.id}
    assert robot and all(a.startswith(("left_panda", "right_panda")) for a in robot), verdict.collisions
    result = ready.start("pick", plan=verdict.plan_id, id=box.id).result(60)
    assert not result.ok and result.error.code == "infeasible", result.error
    assert any(p["b"] == cube.id for p in result.error.collisions), result.error
    assert ready.history == [] and ready.state == State.READY
    for name, was in before.items():
        assert math.dist(true_xy_yaw(ready, name)[:2], was[:2]) < 0.005, name


def test_fingerprint_tells_what_changed() -> None:
    dut = Fingerprint("ready", None, {"obj-1": (0.5, 0.0, 0.1, 0.0)}, {"j1": 0.0})
    same = Fingerprint("ready", None, {"obj-1": (0.501, 0.0, 0.1, 2 * math.pi)}, {"j1": 0.001})
    assert dut.differs(same) is None
    assert dut.differs(Fingerprint("tooled", "obj-1", dut.objects, dut.joints)) == "the robot's state changed"
    assert dut.differs(Fingerprint("ready", None, {"obj-1": (0.52, 0.0, 0.1, 0.0)}, dut.joints)) == "an object moved"
    assert dut.differs(Fingerprint("ready", None, {}, dut.joints)) == "the objects on the table changed"
    assert dut.differs(Fingerprint("ready", None, dut.objects, {"j1": 0.1})) == "the arm moved"
    assert dut.differs(Fingerprint("ready", None, dut.objects, {"j1": math.nan})) == "the arm moved"


def test_collision_pairs_name_the_robot_part_first() -> None:
    assert structured("obj-3 / right_panda_hand") == {"a": "right_panda_hand", "b": "obj-3"}
    assert structured("left_panda_link7 / table") == {"a": "left_panda_link7", "b": "table"}
    assert structured("object 'obj-8' / right_panda_rightfinger") == {"a": "right_panda_rightfinger", "b": "obj-8"}
