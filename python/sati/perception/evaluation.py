"""Judging perception the same way for every pipeline: box accuracy against a synthetic
scene's ground truth, and a reference support plane (numpy RANSAC) for recorded clouds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sati.perception.synthetic import SceneBox


@dataclass(frozen=True)
class WorldBox:
    """A detected box in the world frame (z up): footprint centre, yaw of its longer
    horizontal side, horizontal sizes (longer first) and height."""

    x: float
    y: float
    yaw: float
    length: float
    width: float
    height: float


def box_from_axes(centroid: np.ndarray, axes: np.ndarray, extent: np.ndarray) -> WorldBox:
    """A WorldBox from any oriented box: columns of axes are its unit axes, extent its edge
    lengths along them. The most vertical axis is taken as the height."""
    k = int(np.argmax(np.abs(axes[2, :])))
    horizontal = [i for i in range(3) if i != k]
    horizontal.sort(key=lambda i: -extent[i])
    major = axes[:, horizontal[0]]
    return WorldBox(float(centroid[0]), float(centroid[1]), math.atan2(major[1], major[0]),
                    float(extent[horizontal[0]]), float(extent[horizontal[1]]), float(extent[k]))


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def yaw_error(a: float, b: float) -> float:
    """|a - b| modulo a box's 180-degree symmetry, radians in [0, pi/2]."""
    e = math.fmod(abs(a - b), math.pi)
    return min(e, math.pi - e)


@dataclass(frozen=True)
class BoxErrors:
    """Errors of the detected boxes matched to the true ones (nearest footprint centre within
    match_radius). Distances in metres, angles in radians; maxima over matched boxes."""

    matched: int
    missed: int
    extra: int
    centroid_max: float
    yaw_max: float
    size_max: float
    centroid_median: float
    yaw_median: float
    size_median: float

    def as_dict(self) -> dict[str, float | int]:
        return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


def box_errors(truth: tuple[SceneBox, ...], found: list[WorldBox], match_radius: float = 0.05) -> BoxErrors:
    """Matches each true box to the nearest unused detection and measures the errors.

    Yaw is compared modulo 180 degrees; sizes compare longer with longer side.
    """
    used: set[int] = set()
    cen, yaw, size = [], [], []
    for b in truth:
        best, best_d = -1, match_radius
        for i, f in enumerate(found):
            d = math.hypot(f.x - b.x, f.y - b.y)
            if i not in used and d <= best_d:
                best, best_d = i, d
        if best < 0:
            continue
        used.add(best)
        f = found[best]
        true_yaw = b.yaw if b.sx >= b.sy else b.yaw + math.pi / 2
        cen.append(best_d)
        yaw.append(yaw_error(f.yaw, true_yaw))
        size.append(max(abs(f.length - max(b.sx, b.sy)), abs(f.width - min(b.sx, b.sy)), abs(f.height - b.sz)))

    def stat(values: list[float], fn) -> float:
        return float(fn(values)) if values else float("nan")

    return BoxErrors(
        matched=len(cen), missed=len(truth) - len(cen), extra=len(found) - len(used),
        centroid_max=stat(cen, max), yaw_max=stat(yaw, max), size_max=stat(size, max),
        centroid_median=stat(cen, np.median), yaw_median=stat(yaw, np.median), size_median=stat(size, np.median),
    )


# The reference support plane: plain RANSAC in numpy (no PCL), the judge of the tests and of
# the defaults sweep.

def ransac_plane(points: np.ndarray, up: np.ndarray, *, threshold: float = 0.015, iterations: int = 400,
                 sample: int = 30000, max_angle_deg: float = 60.0, seed: int = 0) -> np.ndarray:
    """(a, b, c, d) of the plane with the most inliers among those whose normal is within
    max_angle_deg of up (normal turned towards up).

    Args:
        points: (n, 3) finite points, metres.
        up: the up direction (any length).
    """
    rng = np.random.default_rng(seed)
    pts = points[rng.choice(len(points), size=min(sample, len(points)), replace=False)]
    up = np.asarray(up, float) / np.linalg.norm(up)
    min_cos = np.cos(np.radians(max_angle_deg))
    best, best_count = None, -1
    for _ in range(iterations):
        a, b, c = pts[rng.choice(len(pts), 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = np.linalg.norm(n)
        if norm < 1e-9:
            continue
        n /= norm
        if n @ up < 0:
            n = -n
        if n @ up < min_cos:
            continue
        count = int((np.abs((pts - a) @ n) < threshold).sum())
        if count > best_count:
            best, best_count = (n, -n @ a), count
    if best is None:
        raise ValueError("no plane faces up within max_angle_deg of up")
    n, d = best
    inliers = points[np.abs(points @ n + d) < threshold]
    centre = inliers.mean(axis=0)
    normal = np.linalg.svd(inliers - centre, full_matrices=False)[2][2]
    if normal @ up < 0:
        normal = -normal
    return np.append(normal, -normal @ centre)


def angle_deg(n1: np.ndarray, n2: np.ndarray) -> float:
    """Angle between two normals (sign ignored), degrees."""
    c = abs(float(np.dot(n1[:3], n2[:3]) / np.linalg.norm(n1[:3]) / np.linalg.norm(n2[:3])))
    return float(np.degrees(np.arccos(min(1.0, c))))
