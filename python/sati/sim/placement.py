"""Seeded randomisation of the object poses of a scene."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sati.sim.scene import ObjectSpec, SceneError, SceneSpec

#: Draws per object before the placement is declared impossible.
MAX_ATTEMPTS = 200


@dataclass(frozen=True)
class Placement:
    """Where an object starts: centre on the table (world x, y in m) and yaw (rad)."""

    x: float
    y: float
    yaw: float


def place_objects(scene: SceneSpec, seed: int) -> dict[str, Placement]:
    """Jitters every object's nominal pose, keeping objects apart and on the table.

    The same ``(scene, seed)`` always gives the same placements. Objects are placed in file
    order; each draw is rejected while its footprint (rectangle or circle) comes closer than
    ``randomise.min_gap`` to an earlier object or closer than ``randomise.margin`` to the table
    edge.

    Args:
        scene: the checked scene.
        seed: any integer.

    Returns:
        Placement per object name.

    Raises:
        SceneError: an object cannot be placed within :data:`MAX_ATTEMPTS` draws (the nominal
            poses overlap, or the table is too crowded for the jitter).
    """
    rng = np.random.default_rng(seed)
    rnd = scene.randomise
    placed: dict[str, Placement] = {}
    jitter = rnd.enabled and (rnd.position > 0 or rnd.yaw > 0)
    for obj in scene.objects:
        _check_on_table(scene, obj)
        for _ in range(MAX_ATTEMPTS if jitter else 1):
            dx, dy, dyaw = 0.0, 0.0, 0.0
            if jitter:
                dx, dy = rng.uniform(-rnd.position, rnd.position, size=2)
                dyaw = rng.uniform(-rnd.yaw, rnd.yaw)
            cand = Placement(
                float(obj.position_xy[0] + dx),
                float(obj.position_xy[1] + dy),
                float(obj.yaw + dyaw),
            )
            if _fits(scene, obj, cand, placed):
                placed[obj.name] = cand
                break
        if obj.name not in placed:
            raise SceneError(
                f"{scene.source}: cannot place {obj.name!r} near {list(obj.position_xy)} without "
                f"overlapping another object or the table edge (min_gap {rnd.min_gap} m, "
                f"margin {rnd.margin} m); move it or reduce [randomise] position"
            )
    return placed


def _table_bounds(scene: SceneSpec, margin: float) -> tuple[np.ndarray, np.ndarray]:
    half = np.divide(scene.table.size, 2)
    return (
        np.subtract(scene.table.center_xy, half) + margin,
        np.add(scene.table.center_xy, half) - margin,
    )


def _check_on_table(scene: SceneSpec, obj: ObjectSpec) -> None:
    nominal = Placement(obj.position_xy[0], obj.position_xy[1], obj.yaw)
    lo, hi = _table_bounds(scene, 0.0)
    poly = footprint(obj, nominal)
    if np.any(poly < lo) or np.any(poly > hi):
        raise SceneError(
            f"{scene.source}: {obj.name!r} at {list(obj.position_xy)} hangs over the edge of the "
            f"table (x {lo[0]:.3f} .. {hi[0]:.3f} m, y {lo[1]:.3f} .. {hi[1]:.3f} m)"
        )


def _fits(scene: SceneSpec, obj: ObjectSpec, cand: Placement, placed: dict[str, Placement]):
    rnd = scene.randomise
    poly = footprint(obj, cand)
    lo, hi = _table_bounds(scene, rnd.margin)
    if np.any(poly < lo) or np.any(poly > hi):
        return False
    return all(
        polygon_distance(poly, footprint(scene.object(name), other)) >= rnd.min_gap
        for name, other in placed.items()
    )


def footprint(obj: ObjectSpec, where: Placement) -> np.ndarray:
    """The object's outline on the table as a convex polygon (N, 2), world x-y, metres."""
    if obj.shape == "cylinder":
        a = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
        local = obj.size[0] / 2 * np.column_stack([np.cos(a), np.sin(a)])
    else:
        hx, hy = obj.size[0] / 2, obj.size[1] / 2
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    c, s = math.cos(where.yaw), math.sin(where.yaw)
    return local @ np.array([[c, s], [-s, c]]) + (where.x, where.y)


def polygon_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance between two convex polygons; 0 when they overlap."""
    if polygons_overlap(a, b):
        return 0.0
    return min(_point_edges_distance(a, b), _point_edges_distance(b, a))


def polygons_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    # Separating-axis test over the edge normals of both polygons.
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for nx, ny in np.column_stack([-edges[:, 1], edges[:, 0]]):
            pa, pb = a @ (nx, ny), b @ (nx, ny)
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _point_edges_distance(points: np.ndarray, poly: np.ndarray) -> float:
    start, end = poly, np.roll(poly, -1, axis=0)
    best = math.inf
    for p in points:
        d = end - start
        t = np.clip(np.einsum("ij,ij->i", p - start, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        best = min(best, float(np.min(np.linalg.norm(start + t[:, None] * d - p, axis=1))))
    return best
