"""The point-cloud obstacle: what the camera sees on the table that perception did not make an
object is avoided by plans, and nothing else becomes an obstacle.

The judge is pybullet on the same URDF with the true shapes of the scene (``PybulletJudge``),
not the core's FCL.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from sati.bench.collision_judge import PybulletJudge
from sati.engine import Session
from sati.engine.clutter import ClutterParams, clutter_points, robot_segments
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject
from sati.engine.world_model import Table

#: A fence of thin posts across the table in front of the left hand: each post is too thin to be
#: an object (fewer points than perception's smallest object), and they stand 1.5 cm apart.
POST_X, POST_YS, POST_D, POST_H = 0.60, [0.12 + 0.02 * i for i in range(9)], 0.005, 0.14
FENCE_SCENE = "\n".join([
    '[scene]\nname = "fence"\ndescription = "thin posts that perception does not segment, and a cube"',
    "[table]\ncenter = [0.625, 0.0]\nsize = [0.55, 1.0]\ntop_z = 0.75",
    "[randomise]\nposition = 0.0\nyaw = 0.0\nmin_gap = 0.01\nmargin = 0.05",
    ('[[objects]]\nname = "red_cube"\nshape = "box"\nsize = [0.04, 0.04, 0.04]\n'
     "colour = [0.85, 0.12, 0.10]\nposition = [0.45, -0.2]"),
    *(f'[[objects]]\nname = "post_{i}"\nshape = "cylinder"\nsize = [{POST_D}, {POST_H}]\n'
      f"colour = [0.3, 0.3, 0.3]\nposition = [{POST_X}, {y:.3f}]\nmass = 0.5\ngraspable = false"
      for i, y in enumerate(POST_YS)),
])


@pytest.fixture(scope="module")
def fence(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Session]:
    path = Path(tmp_path_factory.mktemp("scenes")) / "fence.toml"
    path.write_text(FENCE_SCENE + "\n")
    with Session(scene=path, headless=True, seed=0) as s:
        yield s


def _judge(session: Session) -> PybulletJudge:
    judge = PybulletJudge(session.robot_urdf, session.robot_urdf.with_suffix(".srdf"))
    posts = []
    for i in range(len(POST_YS)):
        pose = session.ground_truth.object_pose(f"post_{i}")
        posts.append({"id": f"post_{i}", "shape": "cylinder", "radius": POST_D / 2, "length": POST_H,
                      "position": pose[0], "orientation": pose[1]})
    judge.set_boxes(posts)
    return judge


def _line_through_fence(session: Session) -> tuple[list[Pose], dict[str, float]]:
    """The left hand's straight line across the fence, pointing down 8 cm above the table."""
    state = session.joint_state()
    down = Pose.from_xyz_rpy(0.0, 0.0, 0.0, math.pi, 0.0, 0.0).orientation
    z = session.world.table.height + 0.08
    y = float(np.mean(POST_YS))
    return [Pose((POST_X - 0.14, y, z), down), Pose((POST_X + 0.12, y, z), down)], state


def _reach_start(session: Session, start: Pose, state: dict[str, float]) -> dict[str, float]:
    traj = session.motion.plan_to_pose("left", start, state, symmetric=False)
    return dict(zip(traj.joint_names, traj.positions[-1], strict=True)) | {
        k: v for k, v in state.items() if k not in traj.joint_names}


def test_the_unsegmented_posts_are_no_objects_but_are_the_obstacle(fence: Session) -> None:
    names = [o.name for o in fence.perceive()]
    assert len(names) == 1, f"perception was to see the cube only, saw {names}"
    voxels = fence.motion.clutter
    assert len(voxels) >= len(POST_YS), "the posts did not become the point-cloud obstacle"
    near = np.abs(voxels[:, 0] - POST_X) < 0.03
    assert near.mean() > 0.9, "the obstacle has voxels away from the posts"
    assert voxels[:, 1].min() < POST_YS[0] + 0.02 and voxels[:, 1].max() > POST_YS[-1] - 0.02


def test_a_straight_line_through_the_posts_stops_before_them(fence: Session) -> None:
    fence.perceive()
    (start, end), state = _line_through_fence(fence)
    at_start = _reach_start(fence, start, state)
    judge = _judge(fence)
    try:
        judge.set_state(at_start.keys(), at_start.values())
        traj, fraction = fence.motion.plan_line("left", at_start, [start, end])
        assert fraction < 0.9, "the hand was let through the posts"
        world, _ = judge.path_clearance(traj.joint_names, np.asarray(traj.positions))
        assert world > 0.0, f"the path that was returned touches a post (distance {world:.3f} m)"

        # The same line without the point-cloud obstacle runs into the posts: the obstacle is
        # what stopped it.
        kept = fence.motion.clutter
        fence.motion.set_clutter(np.zeros((0, 3)))
        try:
            blind, blind_fraction = fence.motion.plan_line("left", at_start, [start, end])
        finally:
            fence.motion.set_clutter(kept)
        assert blind_fraction > 0.99
        world, _ = judge.path_clearance(blind.joint_names, np.asarray(blind.positions))
        assert world <= 0.0, "without the obstacle the line was expected to cross the posts"
    finally:
        judge.close()


def test_a_scene_of_objects_only_has_no_clutter_even_while_holding() -> None:
    with Session(scene="default", headless=True, seed=1) as s:
        assert len(s.motion.clutter) == 0, "objects or the robot became the point-cloud obstacle"
        cube = next(o for o in s.objects() if o.name == "red cube")
        assert s.pick(cube.id).ok
        s.perceive()
        assert len(s.motion.clutter) == 0, "the held object or the arm became the obstacle"


def _table() -> Table:
    hull = ((0.0, -0.5, 0.75), (1.0, -0.5, 0.75), (1.0, 0.5, 0.75), (0.0, 0.5, 0.75))
    return Table(normal=(0.0, 0.0, 1.0), centroid=(0.5, 0.0, 0.75), hull=hull,
                 coefficients=(0.0, 0.0, 1.0, -0.75))


def _blob(centre: tuple[float, float, float], n: int, rng: np.random.Generator) -> np.ndarray:
    return np.asarray(centre) + rng.uniform(-0.01, 0.01, size=(n, 3))


def test_only_points_on_the_table_in_no_object_and_off_the_robot_remain() -> None:
    rng = np.random.default_rng(3)
    box = PerceivedObject("obj-1", "red box", (0.3, 0.0, 0.80), (0, 0, 0, 1), (0.06, 0.06, 0.10), (1, 0, 0))
    clutter = _blob((0.6, 0.2, 0.80), 50, rng)
    cloud = np.vstack([
        clutter,
        _blob((0.3, 0.0, 0.80), 200, rng),         # the box
        _blob((0.6, -0.2, 0.755), 50, rng),       # the table's own noise, below the band
        _blob((1.3, 0.0, 0.80), 50, rng),         # beside the table
        _blob((0.8, 0.0, 0.90), 50, rng),         # the robot's forearm
        np.full((5, 3), np.nan),                  # missing returns
        [[0.6, -0.3, 0.85]],                      # one flying pixel
    ])
    forearm = robot_segments({"a": np.array([0.7, 0.0, 0.9]), "b": np.array([0.9, 0.0, 0.9])}, [("a", "b")])
    voxels = clutter_points(cloud, _table(), [box], forearm)
    assert len(voxels) >= 1
    assert np.all(np.linalg.norm(voxels - [0.6, 0.2, 0.80], axis=1) < 0.03)
    assert len(clutter_points(cloud, None, [box])) == 0
    bounded = clutter_points(rng.uniform([0, -0.5, 0.8], [1, 0.5, 1.2], size=(200000, 3)), _table(), [],
                             params=ClutterParams(min_points_per_voxel=1, max_voxels=500))
    assert len(bounded) == 500
