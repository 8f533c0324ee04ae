"""The point-cloud obstacle: an unsegmented cluster of points blocks the straight path through it.

A seeded blob of points (clutter perception did not turn into an object) sits across the
straight joint-space motion between two hand poses. Without it in the scene the core plans
the straight motion through the blob; with it (shape "points") the path avoids every occupied
voxel, judged by pybullet with one box per occupied voxel.
"""

from __future__ import annotations

import numpy as np
import pytest

from sati import CoreError
from sati.bench.collision_judge import PybulletJudge, densify
from sati.core import CoreProcess

RESOLUTION = 0.02
DOWN = (1.0, 0.0, 0.0, 0.0)



def voxel_boxes(points: np.ndarray, resolution: float) -> list[dict]:
    """One box per occupied voxel, on the same grid as an octree of that resolution."""
    keys = {tuple(k) for k in np.floor(points / resolution).astype(int)}
    return [{"id": f"v{i}", "size": (resolution,) * 3, "position": ((np.array(k) + 0.5) * resolution).tolist()}
            for i, k in enumerate(sorted(keys))]


def test_point_cloud_blocks_a_path_through_an_unsegmented_cluster(core: CoreProcess, panda: dict,
                                                                   panda_judge: PybulletJudge) -> None:
    core.set_state(named_state="ready")
    core.set_scene(clear=True)
    a = core.ik("panda_arm", (0.45, -0.30, 0.35), DOWN, link="panda_hand")
    b = core.ik("panda_arm", (0.45, 0.30, 0.35), DOWN, link="panda_hand")
    start = dict(zip(a["joint_names"], a["positions"]))
    # A blob across the hand's way, 12 cm across (as from a depth camera: its surface points).
    rng = np.random.default_rng(8)
    d = rng.normal(size=(4000, 3))
    blob = np.array([0.45, 0.0, 0.33]) + 0.06 * d / np.linalg.norm(d, axis=1, keepdims=True)
    through = core.plan("panda_arm", goal_positions=b["positions"], state=start)
    assert through.method == "direct"
    boxes = voxel_boxes(blob, RESOLUTION)
    panda_judge.set_boxes(boxes)
    names = a["joint_names"]
    panda_judge.set_state(names, a["positions"])
    world, _ = panda_judge.path_clearance(names, densify(through.trajectory.positions, 0.005))
    assert world < 0, "the straight motion should cross the blob (test set-up)"
    core.set_scene(objects=[{"id": "clutter", "shape": "points", "points": blob, "resolution": RESOLUTION}])
    assert core.check_state(start)["valid"]
    around = core.plan("panda_arm", goal_positions=b["positions"], state=start, timeout=2.0)
    assert around.method == "rrtconnect"
    world, _ = panda_judge.path_clearance(names, densify(around.trajectory.positions, 0.005))
    assert world >= -1e-3, f"the path enters an occupied voxel by {-world * 1e3:.1f} mm"


def test_point_cloud_input_errors_are_named(core: CoreProcess, panda: dict) -> None:
    with pytest.raises(CoreError) as e:
        core.request("set_scene", {"objects": [{"id": "c", "shape": "points", "points": [0.1, 0.2],
                                                "pose": {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}}]})
    assert e.value.code == "invalid_argument" and "x, y, z" in e.value.message
