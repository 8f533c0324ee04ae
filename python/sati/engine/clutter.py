"""The point-cloud obstacle: what the camera sees above the table that perception did not make an
object (MoveIt's octomap role).

After every perception the engine keeps the cloud's points that stand on the table (inside its
hull, in the object band above the plane), lie in no perceived object's box and on no part of the
robot, thins them to one point per voxel that several points occupy, and sends them to the core as
one ``points`` obstacle. Clutter that perception did not segment — a cluster too small or too
sparse to be an object, a pile that is no box — is then avoided by every plan, while the objects
themselves stay boxes that actions may touch.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from sati.engine.poses import rotation_matrix
from sati.engine.types import PerceivedObject
from sati.engine.world_model import Table


@dataclass(frozen=True)
class ClutterParams:
    """Which points become the obstacle.

    Attributes:
        min_height: lowest point above the plane (m); lower ones are the table's own noise
            (perception's object band starts at the same height).
        max_height: highest point above the plane (m).
        object_margin: growth of each perceived object's box before its points are left out (m):
            its edges' mixed pixels are the object, not clutter.
        robot_radius: radius around the robot's links (the segments joining the origins of
            adjacent links) whose points are the robot seeing itself (m).
        voxel: the obstacle's voxel edge (m).
        min_points_per_voxel: a voxel with fewer points is sensor noise (a flying pixel).
        max_voxels: the most voxels sent; beyond it the densest are kept (bounded messages).
    """

    min_height: float = 0.02
    max_height: float = 0.5
    object_margin: float = 0.02
    robot_radius: float = 0.1
    voxel: float = 0.02
    min_points_per_voxel: int = 3
    max_voxels: int = 20000


Segment = tuple[np.ndarray, np.ndarray]


def clutter_points(points: np.ndarray, table: Table | None, objects: Iterable[PerceivedObject],
                   robot: Sequence[Segment] = (), params: ClutterParams | None = None) -> np.ndarray:
    """The obstacle's points: one per occupied voxel (the mean of its points), shape (K, 3).

    Args:
        points: the cloud in the world frame, (N, 3); non-finite rows are ignored.
        table: the perceived support plane; without one there is no clutter.
        objects: the perceived objects (and the held one), whose points are left out.
        robot: the robot's links as segments (start, end) in the world frame.
    """
    p = params or ClutterParams()
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if table is None or len(pts) == 0:
        return np.zeros((0, 3))
    height = _height_above(pts, table)
    pts = pts[(height >= p.min_height) & (height <= p.max_height)]
    pts = pts[table.contains_points(pts[:, :2])]
    for obj in objects:
        pts = pts[~_in_box(pts, obj, p.object_margin)]
    for a, b in robot:
        pts = pts[_segment_distance(pts, a, b) > p.robot_radius]
    return _voxel_means(pts, p.voxel, p.min_points_per_voxel, p.max_voxels)


def robot_segments(link_positions: dict[str, np.ndarray],
                   adjacent: Iterable[tuple[str, str]]) -> list[Segment]:
    """The robot's links as segments between the origins of adjacent links (the kinematic tree)."""
    segments = []
    for a, b in adjacent:
        if a in link_positions and b in link_positions:
            segments.append((np.asarray(link_positions[a], dtype=float),
                             np.asarray(link_positions[b], dtype=float)))
    return segments


def _height_above(pts: np.ndarray, table: Table) -> np.ndarray:
    a, b, c, d = table.coefficients
    n = np.array([a, b, c], dtype=float)
    norm = float(np.linalg.norm(n))
    if norm == 0.0:
        return pts[:, 2] - table.height
    sign = 1.0 if c >= 0 else -1.0  # the normal that faces up
    return sign * (pts @ n + d) / norm


def _in_box(pts: np.ndarray, obj: PerceivedObject, margin: float) -> np.ndarray:
    local = (pts - np.asarray(obj.position, dtype=float)) @ rotation_matrix(obj.orientation)
    half = np.asarray(obj.size, dtype=float) / 2 + margin
    return np.all(np.abs(local) <= half, axis=1)


def _segment_distance(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    length2 = float(ab @ ab)
    t = np.zeros(len(pts)) if length2 == 0.0 else np.clip((pts - a) @ ab / length2, 0.0, 1.0)
    return np.linalg.norm(pts - (a + t[:, None] * ab), axis=1)


def _voxel_means(pts: np.ndarray, voxel: float, min_points: int, max_voxels: int) -> np.ndarray:
    if len(pts) == 0:
        return np.zeros((0, 3))
    keys = np.floor(pts / voxel).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse, pts)
    means = sums / counts[:, None]
    dense = counts >= min_points
    means, counts = means[dense], counts[dense]
    if len(means) > max_voxels:
        means = means[np.argsort(-counts, kind="stable")[:max_voxels]]
    return means
