"""The head camera: an organized 640x480 cloud with Kinect-like depth noise."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from sati.sim import CameraParams, KinectNoiseParams, SimParams, Simulation
from sati.sim.depth_noise import axial_sigma


@pytest.fixture(scope="module")
def cloud(sim: Simulation):
    sim.reset()
    return sim.capture()


def _table_top_points(sim: Simulation, cloud) -> np.ndarray:
    """World points whose ground-truth label is the table, minus its front face."""
    body, _ = sim.capture_labels()
    world = cloud.to_world()
    pts = world[(body == sim.world.table_id) & cloud.valid]
    t = sim.scene.table
    front = t.center_xy[0] - t.size[0] / 2
    return pts[(pts[:, 0] > front + 0.01) & (pts[:, 2] > t.top_z - 0.02)]


def test_cloud_is_organized_with_pose(sim: Simulation, cloud):
    assert cloud.xyz.shape == (480, 640, 3) and cloud.xyz.dtype == np.float32
    assert cloud.rgb.shape == (480, 640, 3) and cloud.rgb.dtype == np.uint8
    assert cloud.frame == "head_camera"
    pos, orn = sim.camera_pose()
    np.testing.assert_allclose(cloud.position, pos, atol=1e-6)
    np.testing.assert_allclose(np.abs(np.dot(cloud.orientation, orn)), 1.0, atol=1e-6)
    # Optical frame: z forward, pointing down at the table.
    rot = np.array(pybullet.getMatrixFromQuaternion(cloud.orientation)).reshape(3, 3)
    assert rot[2, 2] < -0.7, "the camera looks down"
    valid = cloud.valid
    assert 0.7 < valid.mean() < 0.995, "most pixels return, some do not"
    assert np.all(np.isnan(cloud.xyz[~valid]))
    z = cloud.xyz[..., 2][valid]
    assert z.min() >= 0.4 and z.max() <= 4.0  # Kinect range (m)


def test_table_depth_is_plausible_and_noisy_like_a_kinect(sim: Simulation, cloud):
    top = _table_top_points(sim, cloud)
    assert len(top) > 50_000
    residual = top[:, 2] - sim.scene.table.top_z
    assert abs(np.median(residual)) < 0.002  # m: unbiased
    depth = np.linalg.norm(top - np.asarray(cloud.position), axis=1)
    expected = float(np.mean(axial_sigma(depth, KinectNoiseParams())))
    spread = float(np.std(residual))
    # The axial noise along a ray tilted 50–60° from vertical, plus disparity quantisation:
    # within a factor of 3 of the model's sigma, and clearly not noise-free.
    assert expected / 3 < spread < 3 * expected, (spread, expected)


def test_noise_off_gives_exact_geometry_and_noise_is_seeded():
    params = SimParams(camera=CameraParams(noise=KinectNoiseParams(enabled=False)))
    with Simulation("default", seed=1, params=params) as clean:
        cloud = clean.capture()
        top = _table_top_points(clean, cloud)
        assert np.max(np.abs(top[:, 2] - clean.scene.table.top_z)) < 1e-3
    with Simulation("default", seed=1) as a, Simulation("default", seed=1) as b:
        xa, xb = a.capture().xyz, b.capture().xyz
        np.testing.assert_array_equal(xa, xb)


def test_object_points_sit_where_the_object_is(sim: Simulation, cloud):
    body, _ = sim.capture_labels()
    world = cloud.to_world()
    for name in ("red_box", "blue_box", "green_cylinder"):
        mask = (body == sim.world.body(name)) & cloud.valid
        assert mask.sum() > 200, name
        pts = world[mask]
        position, _ = sim.object_pose(name)
        top = position[2] + sim.object_info(name).size[2] / 2
        # Seen from above: the top face and the near side; the highest points are the top.
        assert abs(np.percentile(pts[:, 2], 95) - top) < 0.008, name
        centre = np.median(pts[:, :2], axis=0)
        assert np.linalg.norm(centre - np.asarray(position[:2])) < 0.03, name
        # Colour is the object's.
        rgb = np.median(cloud.rgb[mask], axis=0) / 255.0
        colour = np.asarray(sim.object_info(name).colour[:3])
        assert np.argmax(rgb) == np.argmax(colour), name
