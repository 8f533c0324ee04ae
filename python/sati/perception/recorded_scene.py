"""A recorded cloud in the operator's loop: its objects placed as simulated twins on the table.

``sati run --cloud FILE.pcd`` perceives the recorded cloud once with the core, maps the found
support plane onto the simulated table and builds a scene whose objects are the perceived
boxes (round footprints as cylinders) at the corresponding poses. The session then perceives
that scene with its own camera, so the operator picks, pushes and places the twins with the
simulated robot and every outcome is judged by the simulator, as for any other scene.

Frames: without a sensor pose the plane's normal becomes world z, the camera's optical axis
projected onto the plane becomes world x (the camera looks along +x, as the robot's head
camera does) and the objects' mean footprint centre goes to the table's centre. With a sensor
pose the boxes keep their world x, y and yaw and stand on the table top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sati.core.perception_api import DetectedObject, Segmentation
from sati.perception.evaluation import quaternion_to_matrix
from sati.perception.pcd import read_pcd
from sati.perception.viewpoint import viewpoint_up
from sati.sim.scene import (
    MAX_GRASP_WIDTH,
    MIN_GRASP_WIDTH,
    ObjectSpec,
    RandomiseSpec,
    SceneSpec,
    load_scene,
)

#: Footprints at most this elongated (major / minor) may be round.
ROUND_MAX_ASPECT = 1.25
#: A footprint is round when fewer than this share of its points lie outside the ellipse
#: inscribed in its rectangle (a filled rectangle has 21 % there, a disc none).
ROUND_MAX_CORNER_SHARE = 0.08


@dataclass(frozen=True)
class RecordedScene:
    """The scene built from a recorded cloud.

    Attributes:
        scene: the simulated table and the objects' twins (randomisation off).
        sensor_to_world: 4x4 pose of the recorded sensor in the simulated world.
        segmentation: the core's result on the recorded cloud (sensor frame).
        sensor_xyz: the recorded points, sensor frame (the file's layout; NaN for no return).
        sensor_rgb: their colours, uint8, or None when the file has none.
    """

    scene: SceneSpec
    sensor_to_world: np.ndarray
    segmentation: Segmentation
    sensor_xyz: np.ndarray
    sensor_rgb: np.ndarray | None = None

    def world_cloud(self) -> tuple[np.ndarray, np.ndarray]:
        """The recorded cloud as the operator should see it: its finite points in the simulated
        world, (N, 3) float32 metres, and their (N, 3) uint8 colours (the file's, or grey when it
        has none)."""
        pts = self.sensor_xyz.reshape(-1, 3)
        finite = np.isfinite(pts).all(axis=1)
        world = pts[finite].astype(np.float64) @ self.sensor_to_world[:3, :3].T + self.sensor_to_world[:3, 3]
        if self.sensor_rgb is None:
            rgb = np.full((len(world), 3), 160, np.uint8)
        else:
            rgb = np.asarray(self.sensor_rgb, dtype=np.uint8).reshape(-1, 3)[finite]
        return world.astype(np.float32), rgb


def parse_sensor_pose(text: str | None) -> np.ndarray | None:
    """``x,y,z,qx,qy,qz,qw`` to a 4x4 pose. Raises ValueError with a reason."""
    if text is None:
        return None
    try:
        v = [float(s) for s in text.split(",")]
    except ValueError:
        raise ValueError(f"--sensor-pose needs seven numbers x,y,z,qx,qy,qz,qw, not {text!r}") from None
    q = np.asarray(v[3:], dtype=float)
    if len(v) != 7 or not np.isfinite(v).all() or abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise ValueError(f"--sensor-pose needs seven finite numbers x,y,z,qx,qy,qz,qw with a unit "
                         f"quaternion, not {text!r}")
    pose = np.eye(4)
    pose[:3, :3] = quaternion_to_matrix(q)
    pose[:3, 3] = v[:3]
    return pose


def plane_to_table(seg: Segmentation, center_xy: tuple[float, float], top_z: float) -> np.ndarray:
    """The sensor pose that puts the perceived plane on the table top (see the module docstring)."""
    z = np.asarray(seg.table.normal, dtype=float)
    z /= np.linalg.norm(z)
    look = np.array([0.0, 0.0, 1.0])  # the optical axis
    x = look - look.dot(z) * z
    if np.linalg.norm(x) < 1e-6:  # looking straight down: the image's up (-y) becomes +x
        x = np.array([0.0, -1.0, 0.0]) - (-z[1]) * z
    x /= np.linalg.norm(x)
    rot = np.stack([x, np.cross(z, x), z])  # rows: world axes in the sensor frame
    d = float(seg.table.coefficients[3])
    if seg.objects:
        centre = np.mean([o.centroid for o in seg.objects], axis=0)
    else:
        centre = np.asarray(seg.table.centroid, dtype=float)
    foot = centre - (centre.dot(z) + d) * z  # on the plane
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = np.array([center_xy[0], center_xy[1], top_z]) - rot @ foot
    return pose


def is_round(obj: DetectedObject, points: np.ndarray) -> bool:
    """True when the object's footprint is a disc rather than a rectangle.

    Args:
        obj: the detected box (its frame: z = table normal, x = major axis).
        points: (n, 3) the object's points in the same frame as ``obj``.
    """
    sx, sy = float(obj.size[0]), float(obj.size[1])
    if min(sx, sy) <= 0 or max(sx, sy) / min(sx, sy) > ROUND_MAX_ASPECT or len(points) < 20:
        return False
    local = (points - obj.centroid) @ quaternion_to_matrix(obj.orientation)
    r2 = (2 * local[:, 0] / sx) ** 2 + (2 * local[:, 1] / sy) ** 2
    return float(np.mean(r2 > 1.0)) < ROUND_MAX_CORNER_SHARE


def twin(obj: DetectedObject, points: np.ndarray, pose: np.ndarray, index: int) -> ObjectSpec:
    """The simulated twin of one detected object, placed through ``pose`` (sensor to world)."""
    axes = pose[:3, :3] @ quaternion_to_matrix(obj.orientation)
    centre = pose[:3, :3] @ obj.centroid + pose[:3, 3]
    size = tuple(float(v) for v in obj.size)
    round_ = is_round(obj, points)
    if round_:
        diameter = (size[0] + size[1]) / 2
        size = (diameter, diameter, size[2])
    narrow = min(size[0], size[1])
    colour = (0.6, 0.6, 0.6) if obj.mean_color is None else tuple(float(c) / 255 for c in obj.mean_color)
    return ObjectSpec(
        name=f"recorded_{index}", shape="cylinder" if round_ else "box", size=size,
        colour=(*colour, 1.0), position_xy=(float(centre[0]), float(centre[1])),
        yaw=math.atan2(axes[1, 0], axes[0, 0]),
        graspable=MIN_GRASP_WIDTH <= narrow <= MAX_GRASP_WIDTH)


def recorded_scene(core: Any, path: str | Path, *, sensor_pose: np.ndarray | None = None,
                   base: str = "default") -> RecordedScene:
    """Perceives the cloud in ``path`` and builds its scene on the table of scene ``base``.

    Raises:
        PcdError: the file cannot be read.
        CoreError: the core finds no table (``no_table``, with the reason) or refuses the cloud.
        ValueError: an object of the cloud falls off the simulated table.
    """
    cloud = read_pcd(path)
    seg = core.segment(cloud.xyz, cloud.rgb, params={"return_indices": True}, up=_up(cloud, sensor_pose))
    table = load_scene(base).table
    pose = sensor_pose if sensor_pose is not None else plane_to_table(seg, table.center_xy, table.top_z)
    flat = cloud.xyz.reshape(-1, 3)
    objects = tuple(twin(o, flat[o.indices], pose, i) for i, o in enumerate(seg.objects))
    half = np.asarray(table.size) / 2
    for o in objects:
        if (np.abs(np.asarray(o.position_xy) - table.center_xy) > half).any():
            raise ValueError(f"the cloud's object {o.name} at ({o.position_xy[0]:.2f}, {o.position_xy[1]:.2f}) m "
                             "lies off the simulated table; give another --sensor-pose")
    scene = SceneSpec(name=f"cloud {Path(path).name}",
                      description=f"the objects perceived in {Path(path).name}, as simulated twins",
                      table=table, objects=objects, randomise=RandomiseSpec(enabled=False), source=str(path))
    return RecordedScene(scene=scene, sensor_to_world=pose, segmentation=seg, sensor_xyz=cloud.xyz,
                         sensor_rgb=cloud.rgb)


def _up(cloud: Any, sensor_pose: np.ndarray | None) -> list[float] | None:
    """Up in the sensor frame: from the given pose, else from the PCD VIEWPOINT (or the core's
    optical convention when that is the identity)."""
    if sensor_pose is not None:
        return [float(v) for v in sensor_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])]
    return viewpoint_up(cloud.viewpoint)
