"""Time-optimal parametrization (TOTG) with the real core, judged from the timed waypoints.

Plans are RRTConnect paths (the straight motion not tried, so they have corners) into seeded
shelf cubbies in front of the single Panda (tests/planning/test_exact_verdicts.py). Limits
are judged by sampling the returned waypoints (sati.bench.timing_judge): velocities within
0.5 % and accelerations within 1 % of their limits; deviation from the path within
blend_deviation (1e-6 rad); collisions by pybullet on the densified trajectory.
"""

from __future__ import annotations

import numpy as np
import pytest

from planning.test_exact_verdicts import DENSE_STEP, PENETRATION_TOL, cubby_goals
from sati import CoreError
from sati.bench.collision_judge import PybulletJudge, densify
from sati.bench.timing_judge import corner_speeds, path_deviation, peak_rates, rest_to_rest_duration
from sati.core import CoreProcess
from sati.core.client import Transport

VELOCITY_TOL = 1.005
ACCELERATION_TOL = 1.01


@pytest.fixture(scope="module")
def corner_plans(core: CoreProcess, panda: dict) -> list[tuple]:
    """(boxes, plan) of RRTConnect plans with corners into seeded shelf cubbies."""
    rng = np.random.default_rng(4)
    ready = core.set_state(named_state="ready")
    out = []
    for _, boxes, goal in cubby_goals(core, rng, 40, ready):
        try:
            res = core.plan("panda_arm", goal_positions=goal["positions"], direct=False, timeout=5.0, seed=7,
                            velocity_scaling=0.8, max_acceleration=4.0, joint_accelerations={"panda_joint1": 2.0})
        except CoreError:
            continue
        if len(res.path) >= 3:  # the simplifier may straighten a path completely
            out.append((boxes, res))
        if len(out) == 10:
            break
    assert len(out) >= 8
    return out


def limits(robot: dict, res, scaling: float = 0.8) -> tuple[np.ndarray, np.ndarray]:
    """The velocity and acceleration limits the plans were asked for, in trajectory order."""
    joints = {j["name"]: j for j in robot["joints"]}
    names = res.trajectory.joint_names
    vmax = np.array([joints[n]["max_velocity"] for n in names]) * scaling
    amax = np.array([2.0 if n == "panda_joint1" else 4.0 for n in names])
    return vmax, amax


def test_sampled_velocities_and_accelerations_keep_the_limits(corner_plans: list, panda: dict) -> None:
    for _, res in corner_plans:
        vmax, amax = limits(panda, res)
        rates = peak_rates(res.trajectory.times, res.trajectory.positions, vmax, amax)
        assert rates.velocity <= VELOCITY_TOL, f"a joint reaches {rates.velocity:.3f} of its velocity limit"
        assert rates.acceleration <= ACCELERATION_TOL, (
            f"a joint reaches {rates.acceleration:.3f} of its acceleration limit at t = {rates.acceleration_time:.2f} s")
        assert rates.velocity >= 0.5, "the trajectory is needlessly slow"


def test_corners_are_passed_at_speed_within_the_deviation(corner_plans: list) -> None:
    corners = stops = 0
    for _, res in corner_plans:
        corners += len(res.path) - 2
        stops += res.corner_stops
        assert 0.0 < res.blend_deviation <= 0.1 + 1e-12
        deviation = path_deviation(res.trajectory.positions, res.path)
        assert deviation <= res.blend_deviation + 1e-6, f"{deviation:.4f} rad from the path"
        if res.corner_stops == 0:
            # Through a near reversal the blend's radius, and with it the speed, tends to zero
            # (v <= sqrt(a r)); a turn of at most 120 degrees leaves a blend as wide as its
            # deviation, which must be passed at speed.
            speeds = corner_speeds(res.trajectory.times, res.trajectory.positions, res.path, 0.15)
            d = np.diff(np.asarray(res.path), axis=0)
            d /= np.linalg.norm(d, axis=1)[:, None]
            moderate = np.sum(d[1:] * d[:-1], axis=1) >= -0.5
            if np.any(moderate):
                assert np.nanmin(speeds[moderate]) > 0.05, f"the trajectory all but stops at a corner ({speeds})"
    assert stops <= corners // 10, f"{stops} stops at {corners} corners"


def test_not_longer_than_stopping_at_every_corner(core: CoreProcess, corner_plans: list, panda: dict) -> None:
    for boxes, res in corner_plans:
        vmax, amax = limits(panda, res)
        stopping = rest_to_rest_duration(res.path, vmax, amax)
        assert res.trajectory.duration <= stopping + 1e-6
        # The same path, stopping at its corners (max_deviation 0): the old profile exactly.
        core.set_scene(clear=True, objects=boxes)
        timed = core.time_path("panda_arm", res.path, max_deviation=0.0, velocity_scaling=0.8,
                               max_acceleration=4.0, joint_accelerations={"panda_joint1": 2.0})
        d = np.diff(res.path, axis=0)
        d /= np.linalg.norm(d, axis=1)[:, None]
        turns = int(np.sum(np.sum(d[1:] * d[:-1], axis=1) < 1 - 1e-6))  # the rest are straight through
        assert timed.corner_stops == turns
        assert res.trajectory.duration < timed.trajectory.duration <= stopping * (1 + 1e-6)
    shorter = [res.trajectory.duration / rest_to_rest_duration(res.path, *limits(panda, res))
               for _, res in corner_plans]
    assert np.median(shorter) < 0.8, f"median duration ratio to stopping {np.median(shorter):.2f}"


def test_blends_in_clutter_are_free_under_pybullet(core: CoreProcess, panda: dict, panda_judge: PybulletJudge) -> None:
    """Wide blends (0.4 rad) in shelf cubbies: with the check every trajectory is free under
    pybullet; the same paths with unchecked blends collide at times, so the check matters."""
    rng = np.random.default_rng(7)
    names = [j["name"] for j in panda["joints"][:7]]
    ready = core.set_state(named_state="ready")
    judged = unchecked_hits = shrunk = 0
    for k, boxes, goal in cubby_goals(core, rng, 60, ready):
        try:
            res = core.plan("panda_arm", goal_positions=goal["positions"], direct=False, max_deviation=0.4,
                            timeout=5.0)
        except CoreError:
            continue
        panda_judge.set_boxes(boxes)
        panda_judge.set_state(ready.keys(), ready.values())
        world, self_ = panda_judge.path_clearance(names, densify(res.trajectory.positions, DENSE_STEP))
        assert min(world, self_) >= -PENETRATION_TOL, f"problem {k}: a blend penetrates by {-min(world, self_) * 1e3:.1f} mm"
        judged += 1
        shrunk += res.blend_deviation < 0.4 or res.corner_stops > 0
        loose = core.time_path("panda_arm", res.path, check_collisions=False, max_deviation=0.4)
        world, self_ = panda_judge.path_clearance(names, densify(loose.trajectory.positions, DENSE_STEP))
        unchecked_hits += min(world, self_) < -PENETRATION_TOL
    assert judged >= 15, f"only {judged} problems judged"
    assert unchecked_hits >= 1 and shrunk >= 1, (
        f"no blend needed shrinking ({unchecked_hits} unchecked collide, {shrunk} shrunk): the test shows nothing")


def test_cartesian_paths_keep_to_their_line(core: CoreProcess, robot: dict) -> None:
    core.set_scene(clear=True)
    core.set_state(named_state="ready")
    down = (1.0, 0.0, 0.0, 0.0)
    above = core.ik("left_arm", (0.55, 0.15, 1.0), down)
    start = dict(zip(above["joint_names"], above["positions"], strict=True))
    res = core.plan_cartesian("left_arm", [((0.55, 0.15, 0.85), down), ((0.7, 0.0, 0.85), down)], state=start)
    assert res.fraction == pytest.approx(1.0)
    assert res.blend_deviation <= 1e-3 + 1e-12
    assert res.max_deviation <= 2e-3, f"the tool left its line by {res.max_deviation * 1e3:.1f} mm"
    # The dense steps of each line are passed at speed: the trajectory rests only near the corner.
    assert res.corner_stops <= 2


@pytest.mark.parametrize(("args", "message"), [
    ({"max_deviation": -0.1}, "field 'args.max_deviation'"),
    ({"joint_accelerations": {"left_panda_joint1": 0.0}}, "field 'args.joint_accelerations.left_panda_joint1'"),
    ({"joint_accelerations": {"right_panda_joint1": 1.0}},
     "field 'args.joint_accelerations.right_panda_joint1': 'right_panda_joint1' is not a moving joint of group 'left_arm'"),
    ({"joint_accelerations": {"nope": 1.0}}, "'nope' is not a moving joint of group 'left_arm'"),
    ({"velocity_scaling": 0.0}, "field 'args.velocity_scaling'"),
])
def test_bad_timing_arguments_are_refused(core: CoreProcess, robot: dict, args: dict, message: str) -> None:
    core.set_scene(clear=True)
    core.set_state(named_state="ready")
    raw = Transport(core.endpoint, validate=False)  # the core itself must refuse them
    try:
        with pytest.raises(CoreError) as err:
            raw.request("plan", {"group": "left_arm", "goal": {"named_state": "ready"}, **args})
    finally:
        raw.close()
    assert err.value.code == "invalid_argument"
    assert message in str(err.value)
    with pytest.raises(CoreError) as err:
        core.time_path("left_arm", np.zeros((2, 6)))
    assert err.value.code == "invalid_argument"
    assert "field 'args.path[0]' has 6 numbers; group 'left_arm' has 7 joints" in str(err.value)
    assert core.check_state()["valid"], "the core keeps serving"
