"""The segment op against the real sati-core: accuracy on synthetic clouds, frames, the real
recorded cloud, and every bad input with its error code (the core keeps serving)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sati import CoreError
from sati.core import CoreProcess
from sati.core.client import Transport
from sati.perception.evaluation import box_errors, box_from_axes, quaternion_to_matrix
from sati.perception.pcd import read_pcd
from sati.perception.synthetic import Camera, Scene, SceneBox, SceneCylinder, render
from sati.protocol.validate import ValidationError
from testsupport import shared_data_file

BOXES = (SceneBox(-0.15, 0.0, 0.35, 0.16, 0.08, 0.10), SceneBox(0.15, 0.05, -0.6, 0.12, 0.07, 0.15))


@pytest.fixture(scope="module")
def scene():
    return render(Scene(camera=Camera(distance=1.1, elevation=0.85), boxes=BOXES,
                        cylinders=(SceneCylinder(0.0, 0.17, 0.035, 0.12),), seed=7))


@pytest.fixture(scope="module")
def raw(core: CoreProcess) -> Transport:
    """A second client of the same core that skips client-side validation, so that the core
    itself must refuse what the schema forbids."""
    client = Transport(core.endpoint, validate=False)
    yield client
    client.close()


def _cloud(xyz: np.ndarray) -> dict:
    return {"width": xyz.shape[1], "height": xyz.shape[0], "xyz": np.ascontiguousarray(xyz, "<f4").tobytes()}


def test_boxes_meet_issue_tolerances_in_world_frame(core: CoreProcess, scene) -> None:
    seg = core.segment(scene.xyz, scene.rgb, sensor_position=scene.position, sensor_orientation=scene.orientation)
    assert seg.frame == "world"
    assert len(seg.objects) == 3
    np.testing.assert_allclose(seg.table.normal, [0, 0, 1], atol=2e-3)
    assert abs(seg.table.coefficients[3]) < 0.005  # the table top is z = 0
    boxes = [box_from_axes(o.centroid, quaternion_to_matrix(o.orientation), o.size) for o in seg.objects]
    errors = box_errors(BOXES, boxes)
    assert errors.matched == 2
    assert errors.centroid_max <= 0.01           # 1 cm in the table plane
    assert errors.yaw_max <= math.radians(3.0)   # modulo the box's symmetry
    assert errors.size_max <= 0.015              # 1.5 cm
    for o in seg.objects:
        np.testing.assert_allclose(np.linalg.norm(o.orientation), 1.0, atol=1e-9)
        z_axis = quaternion_to_matrix(o.orientation)[:, 2]
        np.testing.assert_allclose(z_axis, [0, 0, 1], atol=2e-3)
        assert o.centroid[2] == pytest.approx(o.size[2] / 2, abs=0.01)  # stands on the table
        assert quaternion_to_matrix(o.orientation)[0, 0] >= 0  # x . world x >= 0
    red = [o for o in seg.objects if o.mean_color is not None and o.mean_color[0] > 150]
    assert len(red) == 2
    assert set(seg.timing_ms) == {"input", "decimate", "normals", "planes", "hull", "band", "clustering", "boxes", "total"}


def test_without_pose_results_are_in_sensor_frame(core: CoreProcess, scene) -> None:
    seg = core.segment(scene.xyz, params={"return_indices": True})
    assert seg.frame == "sensor"
    assert seg.table.normal @ seg.table.centroid < 0  # the normal points to the sensor origin
    r = quaternion_to_matrix(scene.orientation)
    world = [r @ o.centroid + scene.position for o in seg.objects]
    for b in BOXES:
        assert min(math.hypot(w[0] - b.x, w[1] - b.y) for w in world) <= 0.01
    for o in seg.objects:
        assert o.indices is not None and len(o.indices) == o.point_count
        assert o.mean_color is None  # no rgb was sent
        pts = scene.xyz.reshape(-1, 3)[o.indices]
        assert np.isfinite(pts).all()


def test_empty_table_gives_zero_objects(core: CoreProcess) -> None:
    empty = render(Scene(camera=Camera(distance=1.5, elevation=0.8), seed=3))
    seg = core.segment(empty.xyz, sensor_position=empty.position, sensor_orientation=empty.orientation)
    assert seg.objects == ()
    assert len(seg.table.hull) >= 4


def test_two_objects_two_centimetres_apart_are_two(core: CoreProcess) -> None:
    pair = render(Scene(boxes=(SceneBox(-0.06, 0, 0, 0.10, 0.06, 0.08), SceneBox(0.06, 0, 0, 0.10, 0.06, 0.12)), seed=5))
    seg = core.segment(pair.xyz, sensor_position=pair.position, sensor_orientation=pair.orientation)
    assert len(seg.objects) == 2


def test_real_mug_scene_has_one_mug_sized_object(core: CoreProcess) -> None:
    cloud = read_pcd(shared_data_file("table_scene_mug_stereo_textured.pcd"))
    seg = core.segment(cloud.xyz, cloud.rgb)
    assert len(seg.objects) == 1
    size = seg.objects[0].size
    assert 0.06 < size[0] < 0.16 and 0.04 < size[1] < 0.14 and 0.06 < size[2] < 0.16  # a mug, handle included
    assert seg.table.inlier_count * 4**2 > 100000  # > 100k of 307k pixels at the default decimation 4


def test_no_supporting_plane_is_no_table(core: CoreProcess) -> None:
    v, u = np.mgrid[0:120, 0:160]
    rays = np.stack([(u - 79.5) / 60.0, (v - 59.5) / 60.0, np.ones_like(u, float)], axis=-1)  # 106 deg view
    sphere = (rays / np.linalg.norm(rays, axis=-1, keepdims=True) * 1.5).astype(np.float32)
    with pytest.raises(CoreError) as info:
        core.segment(sphere)
    assert info.value.code == "no_table"
    assert "planar region" in info.value.message


def test_table_not_facing_up_is_no_table(core: CoreProcess, scene) -> None:
    # Claim the camera is rolled by 90 degrees about its optical axis: no plane faces up then.
    roll = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    r = quaternion_to_matrix(scene.orientation) @ roll
    from sati.perception.synthetic import quaternion_from_matrix

    with pytest.raises(CoreError) as info:
        core.segment(scene.xyz, sensor_position=scene.position, sensor_orientation=quaternion_from_matrix(r))
    assert info.value.code == "no_table"
    assert "no upward-facing plane" in info.value.message and "sensor_to_world" in info.value.message


@pytest.mark.parametrize("args, code, words", [
    ({"cloud": {"width": 4, "height": 4, "xyz": b"\x00" * 10}}, "invalid_argument", "args.cloud.xyz has 10 bytes"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.full(48, np.nan, "<f4").tobytes()}}, "invalid_argument", "no finite point"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes(), "rgb": b"\x00" * 5}}, "invalid_argument",
     "args.cloud.rgb has 5 bytes"),
    ({"cloud": {"width": 0, "height": 4, "xyz": b""}}, "invalid_argument", "width"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes()}, "up": [0, 0, 0]}, "invalid_argument",
     "args.up must be a finite, non-zero direction"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes()},
      "sensor_to_world": {"position": [0, 0, float("nan")], "orientation": [0, 0, 0, 1]}}, "invalid_argument", "position"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes()},
      "sensor_to_world": {"position": [0, 0, 0], "orientation": [0, 0, 0, 2]}}, "invalid_argument", "unit quaternion"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes()},
      "params": {"object_min_height": 0.6}}, "invalid_argument", "object_min_height"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes()},
      "params": {"clustering": "spectral"}}, "invalid_argument", "clustering"),
    ({"cloud": {"width": 4, "height": 4, "xyz": np.zeros(48, "<f4").tobytes()},
      "params": {"no_such_param": 1}}, "invalid_argument", "no_such_param"),
])
def test_bad_inputs_get_their_error_codes_and_core_keeps_serving(core: CoreProcess, raw: Transport, args: dict,
                                                                 code: str, words: str) -> None:
    with pytest.raises(CoreError) as info:
        raw.request("segment", args)
    assert info.value.code == code
    assert words in info.value.message, info.value.message
    assert core.hello()["pid"] == core.pid  # same process, still serving


def test_client_refuses_non_finite_pose_before_sending(core: CoreProcess) -> None:
    xyz = np.zeros((4, 4, 3), np.float32)
    with pytest.raises(ValidationError):
        core.segment(xyz, sensor_position=[0, 0, math.inf], sensor_orientation=[0, 0, 0, 1])
    with pytest.raises(ValueError, match=r"\(height, width, 3\) or \(n, 3\)"):
        core.segment(np.zeros((2, 2, 2, 3), np.float32))
    with pytest.raises(ValueError, match="both"):
        core.segment(xyz, sensor_position=[0, 0, 0])
