"""Synthetic organized clouds for tests and benchmarks: a pinhole RGB-D camera looking at a
table with boxes and cylinders, ray cast with numpy, with Kinect-like depth noise
(sigma = 0.0012 + 0.0019 (z - 0.4)^2 m along the ray) and missing returns.

The world frame has z up and the table top at z = 0; the camera's optical frame has x right,
y down, z forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SceneBox:
    """A box resting on the table: footprint centre (x, y), yaw about world z, edge lengths."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    sx: float = 0.1
    sy: float = 0.06
    sz: float = 0.08
    color: tuple[int, int, int] = (200, 40, 40)


@dataclass(frozen=True)
class SceneCylinder:
    """An upright cylinder on the table."""

    x: float = 0.0
    y: float = 0.0
    radius: float = 0.04
    height: float = 0.12
    color: tuple[int, int, int] = (40, 60, 200)


@dataclass(frozen=True)
class Camera:
    """Pinhole intrinsics (pixels) and a pose looking at the world origin from the -y side.

    Attributes:
        distance: metres from the camera to the table centre.
        elevation: radians above the horizontal.
        azimuth: radians about world z (0: the camera is on the -y side).
    """

    width: int = 640
    height: int = 480
    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5
    distance: float = 1.0
    elevation: float = 0.9
    azimuth: float = 0.0

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t): sensor-to-world rotation (columns: right, down, forward) and position."""
        ca, sa = math.cos(self.azimuth), math.sin(self.azimuth)
        eye = np.array([sa * self.distance * math.cos(self.elevation),
                        -ca * self.distance * math.cos(self.elevation),
                        self.distance * math.sin(self.elevation)])
        forward = -eye / np.linalg.norm(eye)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        return np.stack([right, down, forward], axis=1), eye


@dataclass(frozen=True)
class Scene:
    """Everything the renderer draws. Table top: z = 0, |x| <= table_half_x, |y| <= table_half_y;
    a floor at floor_z within |x|, |y| <= floor_half; nothing beyond (no return)."""

    camera: Camera = field(default_factory=Camera)
    boxes: tuple[SceneBox, ...] = ()
    cylinders: tuple[SceneCylinder, ...] = ()
    #: Boxes standing on the floor (beside the table: not counted as its objects).
    floor_boxes: tuple[SceneBox, ...] = ()
    table_half_x: float = 0.8
    table_half_y: float = 0.5
    floor_z: float = -0.72
    floor_half: float = 1.1
    noise: bool = True
    dropout: float = 0.03
    seed: int = 1


@dataclass(frozen=True)
class RenderedScene:
    """A rendered cloud and the pose of the camera that saw it.

    Attributes:
        xyz: float32 (height, width, 3) in the camera's optical frame, NaN for no return.
        rgb: uint8 (height, width, 3).
        position: camera position in the world, metres.
        orientation: camera orientation in the world, quaternion (x, y, z, w).
    """

    xyz: np.ndarray
    rgb: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    scene: Scene

    def sensor_to_world(self) -> dict[str, list[float]]:
        """The pose as the segment op takes it."""
        return {"position": self.position.tolist(), "orientation": self.orientation.tolist()}


def quaternion_from_matrix(r: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(r, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def _plane_hit(o: np.ndarray, d: np.ndarray, z: float, half_x: float, half_y: float) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (z - o[2]) / d[:, 2]
    p = o + t[:, None] * d
    ok = (t > 0) & (np.abs(p[:, 0]) <= half_x) & (np.abs(p[:, 1]) <= half_y)
    return np.where(ok, t, np.inf)


def _box_hit(o: np.ndarray, d: np.ndarray, b: SceneBox, base_z: float = 0.0) -> np.ndarray:
    c, s = math.cos(b.yaw), math.sin(b.yaw)
    r_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> box
    lo = r_t @ (o - np.array([b.x, b.y, base_z + b.sz / 2]))
    ld = d @ r_t.T
    half = np.array([b.sx, b.sy, b.sz]) / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - lo) / ld
        t2 = (half - lo) / ld
    t_near = np.nanmax(np.minimum(t1, t2), axis=1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=1)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def _cylinder_hit(o: np.ndarray, d: np.ndarray, c: SceneCylinder) -> np.ndarray:
    ox, oy = o[0] - c.x, o[1] - c.y
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (ox * d[:, 0] + oy * d[:, 1])
    cq = ox * ox + oy * oy - c.radius**2
    disc = b * b - 4 * a * cq
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
        z = o[2] + t_side * d[:, 2]
        side = np.where((disc >= 0) & (t_side > 0) & (z >= 0) & (z <= c.height), t_side, np.inf)
        t_top = (c.height - o[2]) / d[:, 2]
    p = o + t_top[:, None] * d
    top = np.where((t_top > 0) & (np.hypot(p[:, 0] - c.x, p[:, 1] - c.y) <= c.radius), t_top, np.inf)
    return np.minimum(side, top)


def render(scene: Scene) -> RenderedScene:
    """Ray casts the scene; deterministic for a given scene (its seed included)."""
    cam = scene.camera
    rot, eye = cam.pose()
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    ray_cam = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u, dtype=float)], axis=-1)
    ray_cam = ray_cam.reshape(-1, 3)
    d = ray_cam @ rot.T  # z = 1 in the camera frame, so t is the depth
    n = d.shape[0]
    best = np.full(n, np.inf)
    colour = np.zeros((n, 3), np.uint8)

    def keep(t: np.ndarray, rgb: tuple[int, int, int]) -> None:
        closer = t < best
        best[closer] = t[closer]
        colour[closer] = rgb

    keep(_plane_hit(eye, d, 0.0, scene.table_half_x, scene.table_half_y), (150, 110, 70))
    keep(_plane_hit(eye, d, scene.floor_z, scene.floor_half, scene.floor_half), (90, 90, 90))
    for b in scene.boxes:
        keep(_box_hit(eye, d, b), b.color)
    for b in scene.floor_boxes:
        keep(_box_hit(eye, d, b, scene.floor_z), b.color)
    for c in scene.cylinders:
        keep(_cylinder_hit(eye, d, c), c.color)

    rng = np.random.default_rng(scene.seed)
    depth = best.copy()
    if scene.noise:
        finite = np.isfinite(depth)
        sigma = 0.0012 + 0.0019 * (depth[finite] - 0.4) ** 2
        depth[finite] += sigma * rng.standard_normal(finite.sum())
    depth[rng.random(n) < scene.dropout] = np.inf
    xyz = (ray_cam * depth[:, None]).astype(np.float32)
    xyz[~np.isfinite(depth)] = np.nan
    colour[~np.isfinite(depth)] = 0
    return RenderedScene(
        xyz=xyz.reshape(cam.height, cam.width, 3),
        rgb=colour.reshape(cam.height, cam.width, 3),
        position=eye,
        orientation=quaternion_from_matrix(rot),
        scene=scene,
    )


def tabletop(n_objects: int, *, seed: int = 0, camera: Camera | None = None) -> Scene:
    """A scene of n_objects boxes of random size and yaw on a grid in the camera's view, at
    least 3 cm apart (the benchmark's scenes).

    Raises:
        ValueError: n_objects is not in 0..30.
    """
    if not 0 <= n_objects <= 30:
        raise ValueError(f"n_objects must be in 0..30, not {n_objects}")
    rng = np.random.default_rng(seed)
    cols = max(1, math.ceil(math.sqrt(n_objects * 1.5)))
    rows = max(1, math.ceil(n_objects / cols))
    cell_x, cell_y = 0.9 / cols, 0.6 / rows
    boxes = []
    for k in range(n_objects):
        i, j = k % cols, k // cols
        limit = min(cell_x, cell_y) - 0.03  # footprint diagonal leaves a 3 cm gap
        sx = rng.uniform(0.05, min(0.14, limit * 0.85))
        sy = rng.uniform(0.6, 0.85) * sx
        boxes.append(SceneBox(
            x=-0.45 + (i + 0.5) * cell_x, y=-0.3 + (j + 0.5) * cell_y, yaw=float(rng.uniform(-math.pi / 2, math.pi / 2)),
            sx=float(sx), sy=float(sy), sz=float(rng.uniform(0.05, 0.2)),
        ))
    return Scene(camera=camera or Camera(distance=1.2, elevation=0.9), boxes=tuple(boxes), seed=seed + 1)
