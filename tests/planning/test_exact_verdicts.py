"""Exact verdicts: with the default settings, paths into narrow shelf cubbies are free under
pybullet's exact check, a goal inside the clearance is accepted, and a seed repeats a plan.

The narrow-passage problems are seeded: a cubby (floor, roof, two sides, back) at a random
place in front of the single Panda, 16-22 cm tall and 26-34 cm wide (the hand is 6 x 20 cm),
and a goal with the fingers inside it, pointing in (IK in that scene). Every returned path is
judged by pybullet at states 0.005 rad apart; collision-free means distance >= -1 mm.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from sati import CoreError
from sati.bench.collision_judge import PybulletJudge, densify
from sati.core import CoreProcess

PENETRATION_TOL = 1e-3
DENSE_STEP = 0.005
#: The hand pointing along +x (tool z = world x), quaternion (x, y, z, w).
FORWARD = (0.0, float(np.sin(np.pi / 4)), 0.0, float(np.cos(np.pi / 4)))



def cubby(rng: np.random.Generator) -> tuple[list[dict], np.ndarray]:
    """A shelf cubby open towards the robot (-x) and the hand's goal position inside it."""
    x, y, z = rng.uniform(0.50, 0.70), rng.uniform(-0.3, 0.3), rng.uniform(0.25, 0.65)
    height, width, depth, t = rng.uniform(0.16, 0.22), rng.uniform(0.26, 0.34), 0.30, 0.02
    yaw = rng.uniform(-0.3, 0.3)
    q = (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    centre = np.array([x, y, z])
    parts = {"floor": ((depth, width, t), (0, 0, -height / 2 - t / 2)),
             "roof": ((depth, width, t), (0, 0, height / 2 + t / 2)),
             "left": ((depth, t, height + 2 * t), (0, width / 2 + t / 2, 0)),
             "right": ((depth, t, height + 2 * t), (0, -width / 2 - t / 2, 0)),
             "back": ((t, width + 2 * t, height + 2 * t), (depth / 2 + t / 2, 0, 0))}
    boxes = [{"id": k, "size": s, "position": (centre + rot @ np.array(o)).tolist(), "orientation": q}
             for k, (s, o) in parts.items()]
    goal = centre + rot @ np.array([-depth / 2 + rng.uniform(0.0, 0.08), 0, 0])  # fingers in
    return boxes, goal


def cubby_goals(core: CoreProcess, rng: np.random.Generator, problems: int,
                ready: dict) -> Iterator[tuple[int, list[dict], dict]]:
    """(problem index, boxes, IK goal) of the first `problems` seeded cubbies that leave the
    ready state free and have an IK goal pointing in; the scene is set to each cubby."""
    for k in range(problems):
        boxes, goal_position = cubby(rng)
        core.set_scene(clear=True, objects=boxes)
        if not core.check_state(ready)["valid"]:
            continue  # the cubby is where the arm starts
        try:  # pointing in, IK in this scene (the goal is collision-free under the exact shapes)
            goal = core.ik("panda_arm", goal_position, FORWARD, timeout=0.1, link="panda_hand")
        except CoreError:
            continue
        yield k, boxes, goal


def test_narrow_passage_paths_are_free_under_pybullet(core: CoreProcess, panda: dict, panda_judge: PybulletJudge) -> None:
    rng = np.random.default_rng(20261216)
    names = [j["name"] for j in panda["joints"][:7]]
    ready = core.set_state(named_state="ready")
    solved = tried = 0
    for k, boxes, goal in cubby_goals(core, rng, 200, ready):
        tried += 1
        try:
            res = core.plan("panda_arm", goal_positions=goal["positions"])
        except CoreError as e:
            assert e.code == "timeout", f"problem {k}: {e}"
            continue
        solved += 1
        panda_judge.set_boxes(boxes)
        panda_judge.set_state(ready.keys(), ready.values())
        world, self_ = panda_judge.path_clearance(names, densify(res.trajectory.positions, DENSE_STEP))
        assert world >= -PENETRATION_TOL, f"problem {k}: penetrates the cubby by {-world * 1e3:.1f} mm"
        assert self_ >= -PENETRATION_TOL, f"problem {k}: self-collision by {-self_ * 1e3:.1f} mm"
    # Freedom is the point; the share solved in 1 s is a speed figure that moves with the
    # machine's load (docs/performance.md), only required to be large enough that the check
    # above means something.
    assert tried >= 100 and solved >= 10, f"{solved} of {tried} solved ({200 - tried} skipped)"


def test_goal_with_three_millimetre_clearance_is_accepted(core: CoreProcess, panda: dict,
                                                          panda_judge: PybulletJudge) -> None:
    core.set_state(named_state="ready")
    core.set_scene(clear=True, padding=0.01)
    goal = core.ik("panda_arm", (0.5, 0.0, 0.4), (1.0, 0.0, 0.0, 0.0), link="panda_hand")
    names = goal["joint_names"]
    state = dict(zip(names, goal["positions"]))
    # Slide a box towards the goal hand (from +y) until it touches, then back off 3 mm.
    hand = core.fk(state, links=["panda_hand"])["panda_hand"][0]
    size = (0.1, 0.1, 0.1)
    y = hand[1] + 0.3
    while True:
        core.set_scene(objects=[{"id": "near", "size": size, "position": (hand[0], y - 5e-4, hand[2])}])
        if not core.check_state(state)["valid"]:
            break
        y -= 5e-4
    box = {"id": "near", "size": size, "position": (float(hand[0]), float(y + 0.003), float(hand[2]))}
    core.set_scene(objects=[box])
    panda_judge.set_boxes([box])
    panda_judge.set_state(names, goal["positions"])
    assert 0.002 <= panda_judge.world_distance() <= 0.004  # pybullet agrees: about 3 mm
    res = core.plan("panda_arm", goal_positions=goal["positions"])
    assert not res.clearance_applied  # the goal is inside the 1 cm clearance
    world, _ = panda_judge.path_clearance(names, densify(res.trajectory.positions, DENSE_STEP))
    assert world >= -PENETRATION_TOL


def test_same_seed_gives_the_same_path(core: CoreProcess, panda: dict) -> None:
    # A seed repeats a plan that the time limit does not cut short (its first half, with the
    # clearance, included): a generous limit keeps a loaded machine from cutting it.
    rng = np.random.default_rng(3)
    core.set_state(named_state="ready")
    for _ in range(50):  # a problem that needs RRTConnect (the straight motion collides)
        boxes, goal_position = cubby(rng)
        core.set_scene(clear=True, objects=boxes)
        try:
            goal = core.ik("panda_arm", goal_position, FORWARD, timeout=0.1, link="panda_hand")
            first = core.plan("panda_arm", goal_positions=goal["positions"], seed=11, timeout=10.0)
        except CoreError:
            continue
        if first.method == "rrtconnect":
            break
    else:
        pytest.fail("no cubby problem needed RRTConnect")
    again = core.plan("panda_arm", goal_positions=goal["positions"], seed=11, timeout=10.0)
    assert first.clearance_applied == again.clearance_applied
    assert np.array_equal(first.path, again.path)
    other = core.plan("panda_arm", goal_positions=goal["positions"], seed=12, timeout=10.0)
    assert other.path.shape != first.path.shape or not np.array_equal(other.path, first.path)
