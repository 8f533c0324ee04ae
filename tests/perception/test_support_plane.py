"""The support plane is chosen with gravity: a wall is never the table, however large."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sati import CoreError
from sati.core import CoreProcess
from sati.perception.evaluation import quaternion_to_matrix
from sati.perception.synthetic import Camera, Scene, SceneBox, render

#: A wall 20 cm behind a small table, from a camera 20 deg above the horizontal: the wall's
#: face covers more pixels than the table top.
WALL_SCENE = Scene(camera=Camera(distance=1.3, elevation=0.35), table_half_x=0.45, table_half_y=0.3,
                   boxes=(SceneBox(0.0, 0.0, 0.3, 0.12, 0.08, 0.1),
                          SceneBox(0.0, 0.55, 0.0, 2.4, 0.04, 1.5, color=(200, 200, 190))), seed=4)


def _pixels(rendered, world_test) -> int:
    r = quaternion_to_matrix(rendered.orientation)
    pts = rendered.xyz.reshape(-1, 3)
    ok = np.isfinite(pts).all(axis=1)
    world = pts[ok] @ r.T + rendered.position
    return int(world_test(world).sum())


@pytest.fixture(scope="module")
def wall_scene():
    rendered = render(WALL_SCENE)
    wall = _pixels(rendered, lambda w: np.abs(w[:, 1] - 0.53) < 0.01)  # its face towards the camera
    table = _pixels(rendered, lambda w: (np.abs(w[:, 2]) < 0.01) & (np.abs(w[:, 1]) < 0.3) & (np.abs(w[:, 0]) < 0.45))
    assert wall > table, f"the wall ({wall} px) must be larger than the table ({table} px)"
    return rendered


@pytest.mark.parametrize("with_pose", [True, False])
def test_wall_larger_than_the_table_still_gives_the_table(core: CoreProcess, wall_scene, with_pose: bool) -> None:
    pose = {"sensor_position": wall_scene.position, "sensor_orientation": wall_scene.orientation} if with_pose else {}
    seg = core.segment(wall_scene.xyz, wall_scene.rgb, **pose)
    normal = seg.table.normal if with_pose else quaternion_to_matrix(wall_scene.orientation) @ seg.table.normal
    assert math.degrees(math.acos(min(1.0, normal[2]))) < 3.0
    assert seg.up_source == ("sensor_to_world" if with_pose else "optical_convention")
    heights = sorted(round(float(o.size[2]), 2) for o in seg.objects)
    assert heights == [0.1], heights  # the box; the wall does not stand on the table


def _wall_cloud(normal_axis: str) -> np.ndarray:
    """A level camera (optical frame) seeing only a wall: ahead of it (normal along -z) or
    beside it (normal along x), with 2 mm noise."""
    v, u = np.mgrid[0:240, 0:320]
    rays = np.stack([(u - 159.5) / 262.5, (v - 119.5) / 262.5, np.ones_like(u, float)], axis=-1)
    if normal_axis == "ahead":
        depth = 1.5 / rays[..., 2]
    else:  # the plane x = 0.6, seen where rays go right
        depth = np.where(rays[..., 0] > 0.05, 0.6 / np.maximum(rays[..., 0], 1e-9), np.nan)
    xyz = rays * depth[..., None]
    xyz += np.random.default_rng(1).normal(0.0, 0.002, xyz.shape)
    xyz[np.linalg.norm(xyz, axis=-1) > 6.0] = np.nan
    return xyz.astype(np.float32)


@pytest.mark.parametrize("where", ["ahead", "beside"])
def test_cloud_of_a_wall_only_is_no_table_with_the_reason(core: CoreProcess, where: str) -> None:
    with pytest.raises(CoreError) as info:
        core.segment(_wall_cloud(where))
    assert info.value.code == "no_table"
    assert "no upward-facing plane larger than 5 % of the valid points" in info.value.message
    assert "deg from up" in info.value.message


def test_given_up_overrides_the_optical_convention(core: CoreProcess) -> None:
    """With up = the wall's normal the wall is a valid support (e.g. a camera looking down at a
    floor, whose image shows it 'ahead')."""
    seg = core.segment(_wall_cloud("ahead"), up=[0.0, 0.0, -1.0])
    assert seg.up_source == "up"
    np.testing.assert_allclose(seg.table.normal, [0.0, 0.0, -1.0], atol=0.02)
    assert seg.table.angle_to_up < math.radians(2.0)


def test_unorganized_wall_is_no_table_too(core: CoreProcess) -> None:
    pts = _wall_cloud("ahead").reshape(-1, 3)
    with pytest.raises(CoreError) as info:
        core.segment(pts[np.isfinite(pts).all(axis=1)])
    assert info.value.code == "no_table"


#: A bare table (70 x 60 cm, nothing on it) 72 cm above a floor that fills most of the image,
#: seen from 2 m: the floor has about nine times the table's points.
BARE_TABLE_SCENE = Scene(camera=Camera(distance=2.0, elevation=0.7), table_half_x=0.35, table_half_y=0.3,
                         floor_half=3.0, seed=2)


def _rolled_and_thinned(rendered, roll_deg: float, thin: float) -> tuple[np.ndarray, np.ndarray]:
    """The cloud rolled about the optical axis and with a share of its points dropped; returns
    it and the rotation from its frame to the world."""
    a = math.radians(roll_deg)
    rz = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    xyz = (rendered.xyz.reshape(-1, 3) @ rz.T).reshape(rendered.xyz.shape).astype(np.float32)
    xyz[np.random.default_rng(3).random(xyz.shape[:2]) < thin] = np.nan
    return xyz, quaternion_to_matrix(rendered.orientation) @ rz.T


@pytest.mark.parametrize("roll_deg, thin", [(0.0, 0.0), (20.0, 0.0), (0.0, 0.3), (20.0, 0.3)])
def test_bare_table_beside_a_larger_floor_is_the_support(core: CoreProcess, roll_deg: float, thin: float) -> None:
    rendered = render(BARE_TABLE_SCENE)
    table = _pixels(rendered, lambda w: np.abs(w[:, 2]) < 0.01)
    floor = _pixels(rendered, lambda w: np.abs(w[:, 2] - BARE_TABLE_SCENE.floor_z) < 0.01)
    assert floor > 5 * table, f"the floor ({floor} px) must be much larger than the table ({table} px)"
    xyz, to_world = _rolled_and_thinned(rendered, roll_deg, thin)
    seg = core.segment(xyz, rendered.rgb)  # no pose: the optical convention's up
    normal = to_world @ seg.table.normal
    centroid = to_world @ seg.table.centroid + rendered.position
    assert math.degrees(math.acos(min(1.0, normal[2]))) < 2.0
    assert abs(centroid[2]) < 0.01, f"the chosen plane is at z = {centroid[2]:.3f} m, not the table top (0)"
    assert len(seg.objects) == 0


def test_bare_table_wins_with_the_sensor_pose_too(core: CoreProcess) -> None:
    rendered = render(BARE_TABLE_SCENE)
    seg = core.segment(rendered.xyz, rendered.rgb, sensor_position=rendered.position,
                       sensor_orientation=rendered.orientation)
    assert abs(seg.table.centroid[2]) < 0.01
    assert seg.table.confidence == pytest.approx(1.0)  # the floor is on another level


#: Two views of the low-table scenes: 1.6 m away 43 deg above the horizontal, and 2 m away
#: 30 deg above it from another side (more floor, the table smaller in the image).
LOW_TABLE_CAMERAS = {"near": Camera(distance=1.6, elevation=0.75),
                     "far": Camera(distance=2.0, elevation=0.52, azimuth=0.6)}


def _low_table_scene(height: float, camera: Camera) -> Scene:
    """A 80 x 60 cm table `height` above a floor that fills most of the image, with two boxes on
    it and a crate on the floor beside it (so the floor carries an object too)."""
    return Scene(camera=camera, table_half_x=0.4, table_half_y=0.3,
                 floor_z=-height, floor_half=2.5,
                 boxes=(SceneBox(-0.1, 0.0, 0.3, 0.1, 0.07, 0.12),
                        SceneBox(0.15, 0.05, 1.0, 0.08, 0.08, 0.06, color=(40, 200, 40))),
                 floor_boxes=(SceneBox(0.9, 0.4, 0.2, 0.3, 0.25, 0.2, color=(200, 200, 40)),), seed=5)


@pytest.fixture(scope="module")
def low_tables() -> dict[tuple[float, str], object]:
    return {(h, view): render(_low_table_scene(h, camera)) for h in (0.3, 0.4, 0.75)
            for view, camera in LOW_TABLE_CAMERAS.items()}


def _assert_the_table_and_its_boxes(seg, to_world: np.ndarray, position: np.ndarray) -> None:
    normal = to_world @ seg.table.normal
    centroid = to_world @ seg.table.centroid + position
    assert math.degrees(math.acos(min(1.0, normal[2]))) < 2.0
    assert abs(centroid[2]) < 0.01, f"the chosen plane is at z = {centroid[2]:.3f} m, not the table top (0)"
    heights = sorted(round(float(o.size[2]), 2) for o in seg.objects)
    assert len(heights) == 2 and abs(heights[0] - 0.06) <= 0.015 and abs(heights[1] - 0.12) <= 0.015, heights


@pytest.mark.parametrize("view", sorted(LOW_TABLE_CAMERAS))
@pytest.mark.parametrize("height", [0.3, 0.4, 0.75])
@pytest.mark.parametrize("roll_deg, thin", [(0.0, 0.0), (20.0, 0.0), (0.0, 0.3)])
@pytest.mark.parametrize("layout", ["organized", "unorganized"])
def test_table_carrying_objects_wins_over_the_floor_at_any_height(core: CoreProcess, low_tables, view: str,
                                                                  height: float, roll_deg: float, thin: float,
                                                                  layout: str) -> None:
    """A table lower than the tallest object (30, 40 cm) stands in the floor's object band, yet it
    is the support: it carries the objects. The floor has several times its points."""
    rendered = low_tables[(height, view)]
    table = _pixels(rendered, lambda w: np.abs(w[:, 2]) < 0.01)
    floor = _pixels(rendered, lambda w: np.abs(w[:, 2] + height) < 0.01)
    assert floor > 3 * table, f"the floor ({floor} px) must be much larger than the table ({table} px)"
    xyz, to_world = _rolled_and_thinned(rendered, roll_deg, thin)
    if layout == "unorganized":
        pts = xyz.reshape(-1, 3)
        xyz = pts[np.isfinite(pts).all(axis=1)]
    seg = core.segment(xyz)  # no pose: the optical convention's up
    assert seg.method == layout
    _assert_the_table_and_its_boxes(seg, to_world, rendered.position)


@pytest.mark.parametrize("height", [0.3, 0.4])
def test_low_table_wins_with_the_sensor_pose_too(core: CoreProcess, low_tables, height: float) -> None:
    rendered = low_tables[(height, "near")]
    seg = core.segment(rendered.xyz, rendered.rgb, sensor_position=rendered.position,
                       sensor_orientation=rendered.orientation)
    assert seg.up_source == "sensor_to_world"
    _assert_the_table_and_its_boxes(seg, np.eye(3), np.zeros(3))


@pytest.mark.parametrize("height", [0.3, 0.75])
@pytest.mark.parametrize("roll_deg, thin", [(0.0, 0.0), (20.0, 0.0), (0.0, 0.3)])
def test_distant_table_cut_into_fragments_by_its_boxes_is_still_the_support(core: CoreProcess, height: float,
                                                                           roll_deg: float, thin: float) -> None:
    """2.3 m away (8 mm depth noise) the boxes and their shadows cut the table's image into
    planar pieces each smaller than plane_min_inliers; together they are the table."""
    rendered = render(_low_table_scene(height, Camera(distance=2.3, elevation=0.52, azimuth=0.6)))
    xyz, to_world = _rolled_and_thinned(rendered, roll_deg, thin)
    seg = core.segment(xyz)
    assert seg.method == "organized"
    _assert_the_table_and_its_boxes(seg, to_world, rendered.position)
