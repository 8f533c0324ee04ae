"""Paths whose edges slip past an obstacle between their checked states are mended, and free.

RRTConnect's search checks sampled states only; an edge of its path may pass its states and
still fail the certification in between. The planner then gives that edge a free middle state
(`mended_edges` in the reply) before it falls back to a fully certified search. On the
MotionBenchMaker problems (the robowflex Panda, fetched as in test_robots.py) that happens on
a few percent of the paths; every returned path, mended or not, must be free under pybullet
with the true shapes.
"""

from __future__ import annotations

import pytest

from sati.bench import mbm
from sati.bench.collision_judge import PybulletJudge, densify
from sati.core import CoreProcess

ARM = [f"panda_joint{i}" for i in range(1, 8)]
PER_SCENARIO = 25
JUDGE_STEP = 0.01  # rad, as the MBM benchmark judges
PENETRATION_TOL = 1e-3  # m, pybullet's convex-hull slack


def test_mended_paths_are_free_under_pybullet() -> None:
    try:
        root = mbm.resources()
    except mbm.ResourcesUnavailable as e:
        pytest.skip(f"MotionBenchMaker problems not available: {e}")
    problems = mbm.problems(root, per_scenario=PER_SCENARIO, scenarios=("bookshelf_small", "bookshelf_tall", "cage"))
    judge = PybulletJudge(root / "panda.urdf", root / "panda.srdf")
    mended = solved = 0
    try:
        with CoreProcess() as core:
            core.load_robot(str(root / "panda.urdf"), srdf=str(root / "panda.srdf"))
            for prob in problems:
                core.set_scene(clear=True, objects=list(prob.objects))
                res = core.plan(prob.group, goal_joints=prob.goal, state=prob.start, timeout=2.0, seed=1)
                solved += 1
                mended += res.mended_edges > 0
                judge.set_boxes(prob.objects)
                judge.set_state(list(prob.start), list(prob.start.values()))
                world, self_ = judge.path_clearance(ARM, densify(res.path, JUDGE_STEP))
                where = f"{prob.scenario} #{prob.index} ({res.mended_edges} edges mended)"
                assert world >= -PENETRATION_TOL, f"{where}: penetrates an obstacle by {-world * 1e3:.1f} mm"
                assert self_ >= -PENETRATION_TOL, f"{where}: self-collision by {-self_ * 1e3:.1f} mm"
    finally:
        judge.close()
    assert solved == len(problems)
    assert mended >= 1, "no path needed mending: the test no longer exercises it"
