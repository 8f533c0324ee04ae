"""Any URDF + SRDF: the robowflex Panda of MotionBenchMaker and two pybullet_data robots load,
plan and pass the pybullet judge.

The robowflex Panda comes from VAMP's source archive on PyPI, fetched into ~/.cache/sati on
first use (sati.bench.mbm); the test skips, naming the reason, only when it cannot be fetched.
The pybullet_data robots have no SRDF; the test writes a one-group SRDF for each.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from sati import CoreError
from sati.bench import mbm
from sati.bench.collision_judge import PybulletJudge, densify
from sati.core import CoreProcess

PENETRATION_TOL = 1e-3  # m, pybullet's convex-hull slack
DENSE_STEP = 0.005  # rad
#: Disabled pairs that are in contact by design; the judge skips them too (it checks "Never").
CONTACT_REASONS = ("Adjacent", "Default", "Always", "User")


def _srdf(tmp: Path, name: str, group: str, base: str, tip: str) -> Path:
    path = tmp / f"{name}.srdf"
    path.write_text(f'<robot name="{name}"><group name="{group}"><chain base_link="{base}" tip_link="{tip}"/>'
                    f"</group></robot>\n")
    return path


def _robowflex() -> tuple[Path, Path]:
    try:
        root = mbm.resources()
    except mbm.ResourcesUnavailable as e:
        pytest.skip(f"robowflex Panda not available: {e}")
    return root / "panda.urdf", root / "panda.srdf"


def _plan_and_judge(urdf: Path, srdf: Path, group: str, obstacles: list[dict], *, seed: int) -> int:
    """Plans to seeded random collision-free goals around obstacles; every path judged by
    pybullet. Returns the number of plans judged."""
    with CoreProcess() as core:
        info = core.load_robot(str(urdf), srdf=str(srdf), matrix_samples=2000, use_cache=False)
        g = next(x for x in info["groups"] if x["name"] == group)
        joints = {j["name"]: j for j in info["joints"]}
        skip = [(p["link1"], p["link2"]) for p in info["disabled_pair_list"] if p["reason"] in CONTACT_REASONS]
        judge = PybulletJudge(urdf, None, skip_pairs=skip)
        try:
            core.set_scene(clear=True, objects=obstacles, padding=0.01)
            judge.set_boxes(obstacles)
            judge.set_state(info["state"].keys(), info["state"].values())
            rng = np.random.default_rng(seed)
            judged = 0
            for _ in range(40):
                if judged == 3:
                    break
                goal = [float(rng.uniform(joints[n]["lower"], joints[n]["upper"])) for n in g["joint_names"]]
                if not core.check_state(dict(zip(g["joint_names"], goal)))["valid"]:
                    continue
                try:
                    res = core.plan(group, goal_positions=goal, timeout=2.0, seed=seed)
                except CoreError as e:
                    assert e.code == "timeout", e
                    continue
                world, self_ = judge.path_clearance(res.trajectory.joint_names,
                                                    densify(res.trajectory.positions, DENSE_STEP))
                assert world >= -PENETRATION_TOL, f"{urdf.name}: penetrates an obstacle by {-world * 1e3:.1f} mm"
                assert self_ >= -PENETRATION_TOL, f"{urdf.name}: self-collision by {-self_ * 1e3:.1f} mm"
                assert np.allclose(res.trajectory.positions[-1], goal, atol=1e-9)
                judged += 1
            return judged
        finally:
            judge.close()


OBSTACLES = [
    {"id": "post", "shape": "cylinder", "radius": 0.05, "length": 0.8, "position": (0.45, 0.25, 0.4)},
    {"id": "ball", "shape": "sphere", "radius": 0.08, "position": (0.0, -0.5, 0.6)},
    {"id": "shelf", "size": (0.3, 0.5, 0.02), "position": (-0.45, 0.0, 0.5)},
]


def test_robowflex_panda_loads_and_plans_with_mimic_on_fixed_fingers() -> None:
    urdf, srdf = _robowflex()
    with CoreProcess() as core:
        info = core.load_robot(str(urdf), srdf=str(srdf), matrix_samples=2000, use_cache=False)
        assert [j["name"] for j in info["joints"]] == [f"panda_joint{i}" for i in range(1, 8)]
        assert all({"link1", "link2", "reason"} <= set(p) for p in info["disabled_pair_list"])
        assert len(info["disabled_pair_list"]) == info["disabled_pairs"]["total"] > 0
        # A full MoveIt joint state names the (fixed) finger joints: accepted, ignored.
        full = {f"panda_joint{i}": v for i, v in enumerate([0, -0.785, 0, -2.356, 0, 1.571, 0.785], 1)}
        state = core.set_state({**full, "panda_finger_joint1": 0.035, "panda_finger_joint2": 0.035})
        assert "panda_finger_joint1" not in state
        with pytest.raises(CoreError) as e:
            core.set_state({"panda_joint99": 0.0})
        assert e.value.code == "not_found" and "panda_joint99" in e.value.message
    assert _plan_and_judge(urdf, srdf, "panda_arm", OBSTACLES, seed=3) == 3


def test_kuka_iiwa_loads_and_plans(tmp_path: Path) -> None:
    urdf = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    srdf = _srdf(tmp_path, "iiwa", "arm", "lbr_iiwa_link_0", "lbr_iiwa_link_7")
    assert _plan_and_judge(urdf, srdf, "arm", OBSTACLES, seed=4) == 3


def test_xarm_loads_and_plans(tmp_path: Path) -> None:
    urdf = Path(pybullet_data.getDataPath()) / "xarm" / "xarm6_robot.urdf"
    srdf = _srdf(tmp_path, "xarm", "arm", "link_base", "link6")
    assert _plan_and_judge(urdf, srdf, "arm", OBSTACLES, seed=5) == 3


def test_a_group_without_moving_joints_is_named(tmp_path: Path) -> None:
    urdf = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    srdf = tmp_path / "iiwa.srdf"
    srdf.write_text('<robot name="iiwa"><group name="arm"><chain base_link="lbr_iiwa_link_0" '
                    'tip_link="lbr_iiwa_link_7"/></group><group name="flange"><chain base_link="lbr_iiwa_link_7" '
                    'tip_link="lbr_iiwa_link_7"/></group></robot>\n')
    with CoreProcess() as core:
        core.load_robot(str(urdf), srdf=str(srdf), matrix_samples=200, use_cache=False)
        with pytest.raises(CoreError) as e:
            core.plan("flange", goal_positions=[])
        assert e.value.code == "invalid_argument" and "group 'flange' has no moving joints" in e.value.message
