"""The support plane and the objects on PCL's real recorded clouds (../shared/data), judged
by an independent numpy RANSAC, and on variations of them (rolled, thinned, flattened)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sati.core import CoreProcess
from sati.core.perception_api import Segmentation
from sati.perception.evaluation import angle_deg, ransac_plane
from sati.perception.pcd import read_pcd
from sati.perception.viewpoint import viewpoint_up
from testsupport import shared_data_file

MUG = "table_scene_mug_stereo_textured.pcd"
FRAMES = ("frame_20121214T142256.068683.pcd", "frame_20121214T142256.332395.pcd")
#: The floor frames' objects a person sees (README of ../shared/data): name -> height, metres.
FLOOR_OBJECTS = {"laptop": 0.24, "box": 0.09}
#: The default object_min_height of the segment op (docs/perception.md).
MIN_HEIGHT = 0.02


def _load(name: str):
    return read_pcd(shared_data_file(name))


def _segment(core: CoreProcess, xyz: np.ndarray, rgb, cloud) -> Segmentation:
    return core.segment(xyz, rgb, up=viewpoint_up(cloud.viewpoint))


def _finite(xyz: np.ndarray) -> np.ndarray:
    pts = xyz.reshape(-1, 3)
    return pts[np.isfinite(pts).all(axis=1)].astype(float)


def _flat(xyz: np.ndarray, rgb):
    ok = np.isfinite(xyz).all(axis=-1)
    return xyz[ok].reshape(1, -1, 3), (rgb[ok].reshape(1, -1, 3) if rgb is not None else None)


def _by_height(seg: Segmentation) -> dict[str, object]:
    """The floor objects by name: the object whose height is nearest the named one, within 3 cm."""
    found = {}
    for name, height in FLOOR_OBJECTS.items():
        best = min(seg.objects, key=lambda o: abs(o.size[2] - height), default=None)
        if best is not None and abs(best.size[2] - height) < 0.03:
            found[name] = best
    return found


@pytest.mark.parametrize("name", [MUG, *FRAMES])
@pytest.mark.parametrize("layout", ["organized", "unorganized"])
def test_support_plane_is_the_reference_ransac_plane(core: CoreProcess, name: str, layout: str) -> None:
    cloud = _load(name)
    xyz, rgb = (cloud.xyz, cloud.rgb) if layout == "organized" else _flat(cloud.xyz, cloud.rgb)
    seg = _segment(core, xyz, rgb, cloud)
    assert seg.method == layout
    reference = ransac_plane(_finite(cloud.xyz), up=np.array([0.0, -1.0, 0.0]))
    assert angle_deg(seg.table.coefficients, reference) < 5.0
    # Same plane, not a parallel one: the reference plane passes through the table's centroid.
    assert abs(reference[:3] @ seg.table.centroid + reference[3]) < 0.03
    assert seg.table.inlier_count > 0 and 0.0 <= seg.table.confidence <= 1.0
    assert math.degrees(seg.table.angle_to_up) < 70.0
    assert all(o.size[2] >= MIN_HEIGHT - 1e-6 for o in seg.objects)


def _judge_height(cloud_xyz: np.ndarray, obj, plane: np.ndarray) -> float:
    """The 98th percentile height above the reference plane of the cloud's points inside the
    object's footprint (a box 1 cm smaller on each side), metres."""
    from sati.perception.evaluation import quaternion_to_matrix

    pts = _finite(cloud_xyz)
    r = quaternion_to_matrix(np.asarray(obj.orientation))
    local = (pts - obj.centroid) @ r
    inside = (np.abs(local[:, 0]) < obj.size[0] / 2 - 0.01) & (np.abs(local[:, 1]) < obj.size[1] / 2 - 0.01)
    heights = pts[inside] @ plane[:3] + plane[3]
    return float(np.percentile(heights, 98))


@pytest.mark.parametrize("name", FRAMES)
@pytest.mark.parametrize("layout", ["organized", "unorganized"])
def test_floor_frames_have_the_laptop_and_the_box(core: CoreProcess, name: str, layout: str) -> None:
    cloud = _load(name)
    xyz, rgb = (cloud.xyz, cloud.rgb) if layout == "organized" else _flat(cloud.xyz, cloud.rgb)
    seg = _segment(core, xyz, rgb, cloud)
    found = _by_height(seg)
    assert set(found) == set(FLOOR_OBJECTS), [tuple(np.round(o.size, 3)) for o in seg.objects]
    reference = ransac_plane(_finite(cloud.xyz), up=np.array([0.0, -1.0, 0.0]))
    for obj in found.values():
        assert abs(obj.size[2] - _judge_height(cloud.xyz, obj, reference)) < 0.02


def _roll(xyz: np.ndarray, degrees: float) -> tuple[np.ndarray, np.ndarray]:
    a = math.radians(degrees)
    r = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return (xyz.reshape(-1, 3) @ r.T).reshape(xyz.shape).astype(np.float32), r


def _thin(xyz: np.ndarray, share: float, seed: int = 3) -> np.ndarray:
    out = xyz.copy()
    out[np.random.default_rng(seed).random(xyz.shape[:2]) < share] = np.nan
    return out


#: Objects compared between a cloud and its variation: those well above min_cluster_size (300
#: points), which thinning by 30 % can push below it (a 425-point fragment of the cabinet).
SOLID_POINTS = 1000


def _assert_same_scene(a: Segmentation, b: Segmentation, b_to_a: np.ndarray, kept: float = 1.0,
                       solid_points: int = SOLID_POINTS) -> None:
    """The same plane (2 deg, 2 cm) and the same objects of more than SOLID_POINTS points
    (centre 3 cm, height 3 cm: the ragged cabinet parts move their 99 % top by up to 2.4 cm
    when thinned) in both directions; kept is the share of points b kept."""
    normal_b = b_to_a @ b.table.normal
    assert angle_deg(a.table.normal, normal_b) < 2.0
    assert abs(a.table.coefficients[:3] @ (b_to_a @ b.table.centroid) + a.table.coefficients[3]) < 0.02
    for first, second, to_first in ((a, b, b_to_a), (b, a, b_to_a.T)):
        for obj in first.objects:
            if obj.point_count < solid_points * (1.0 if first is a else kept):
                continue
            near = min(second.objects, key=lambda o: np.linalg.norm(to_first @ o.centroid - obj.centroid))
            assert np.linalg.norm(to_first @ near.centroid - obj.centroid) < 0.03, np.round(obj.size, 3)
            assert abs(near.size[2] - obj.size[2]) < 0.03


@pytest.mark.parametrize("name", [MUG, *FRAMES])
def test_rolled_camera_gives_the_same_plane_and_objects(core: CoreProcess, name: str) -> None:
    cloud = _load(name)
    base = _segment(core, cloud.xyz, cloud.rgb, cloud)
    rolled_xyz, r = _roll(cloud.xyz, 20.0)
    rolled = core.segment(rolled_xyz, cloud.rgb)
    _assert_same_scene(base, rolled, r.T)


@pytest.mark.parametrize("name", [MUG, *FRAMES])
def test_thinned_cloud_gives_the_same_plane_and_objects(core: CoreProcess, name: str) -> None:
    cloud = _load(name)
    base = _segment(core, cloud.xyz, cloud.rgb, cloud)
    thinned = _segment(core, _thin(cloud.xyz, 0.3), cloud.rgb, cloud)
    if name == MUG:
        _assert_same_scene(base, thinned, np.eye(3), kept=0.7)
        return
    # The floor frames: the plane, and the laptop and the box (2 cm, 3 cm). The cabinet's ragged
    # fragments at 1.5 m (e.g. a 43 x 6 x 12 cm strip) split differently with 30 % fewer points.
    _assert_same_scene(base, thinned, np.eye(3), kept=0.7, solid_points=10**9)
    before, after = _by_height(base), _by_height(thinned)
    assert set(before) == set(after) == set(FLOOR_OBJECTS)
    for key in FLOOR_OBJECTS:
        assert np.linalg.norm(before[key].centroid - after[key].centroid) < 0.03
        assert abs(before[key].size[2] - after[key].size[2]) < 0.02


@pytest.mark.parametrize("name", FRAMES)
@pytest.mark.parametrize("variation", ["recorded", "rolled", "thinned"])
def test_floor_frames_report_no_cabinet_cut_by_the_image_edge(core: CoreProcess, name: str, variation: str) -> None:
    """The cabinet at the image's top right is cut by the field of view: its parts are not
    reported (edge_margin_px), and every solid object left is the laptop or the box; with
    edge_margin_px 0 the cut parts are back."""
    cloud = _load(name)
    xyz = {"recorded": cloud.xyz, "rolled": _roll(cloud.xyz, 20.0)[0], "thinned": _thin(cloud.xyz, 0.3)}[variation]
    up = viewpoint_up(cloud.viewpoint) if variation != "rolled" else None
    seg = core.segment(xyz, cloud.rgb, up=up)
    solid = [o for o in seg.objects if o.point_count >= SOLID_POINTS * 0.7]
    found = _by_height(seg)
    assert set(found) == set(FLOOR_OBJECTS)
    assert sorted(id(o) for o in solid) == sorted(id(o) for o in found.values()), \
        [tuple(np.round(o.size, 3)) for o in solid]
    kept = core.segment(xyz, cloud.rgb, up=up, params={"edge_margin_px": 0})
    assert len([o for o in kept.objects if o.point_count >= SOLID_POINTS * 0.7]) > len(solid)


@pytest.mark.parametrize("name", FRAMES)
@pytest.mark.parametrize("layout", ["organized", "unorganized"])
def test_crop_to_the_laptop_and_the_box_keeps_the_floor(core: CoreProcess, name: str, layout: str) -> None:
    """The issue's crop (the image cut to the laptop and the box, 30 px around them): the box's
    top is not the support, the floor under them is, and both objects are found. (Cut closer,
    10 px, the crop's edge cuts the laptop, which is then dropped as cut by the field of view.)"""
    cloud = _load(name)
    up = viewpoint_up(cloud.viewpoint)
    full = core.segment(cloud.xyz, cloud.rgb, up=up, params={"return_indices": True})
    width = cloud.xyz.shape[1]
    pixels = np.concatenate([np.asarray(o.indices) for o in _by_height(full).values()])
    rows, cols = pixels // width, pixels % width
    keep = np.zeros(cloud.xyz.shape[:2], bool)
    keep[max(0, rows.min() - 30):rows.max() + 31, max(0, cols.min() - 30):cols.max() + 31] = True
    xyz = np.where(keep[..., None], cloud.xyz, np.nan).astype(np.float32)
    if layout == "unorganized":
        xyz = xyz[np.isfinite(xyz).all(axis=-1)].reshape(1, -1, 3)
    seg = core.segment(xyz, up=up)
    assert seg.method == layout
    assert angle_deg(seg.table.coefficients, full.table.coefficients) < 2.0
    offset = full.table.coefficients[:3] @ seg.table.centroid + full.table.coefficients[3]
    assert abs(offset) < 0.01, f"the chosen plane is {offset:.3f} m above the floor"
    assert set(_by_height(seg)) == set(FLOOR_OBJECTS), [tuple(np.round(o.size, 3)) for o in seg.objects]
