"""Footprints of boxes on the table, for checking that a target is free."""

from __future__ import annotations

import math

import numpy as np

from sati.engine.types import PerceivedObject


def footprint(x: float, y: float, yaw: float, size_x: float, size_y: float) -> np.ndarray:
    """The four corners (4, 2) of a box footprint centred at (x, y), rotated by yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size_x / 2, size_y / 2
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return corners @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def object_footprint(obj: PerceivedObject) -> np.ndarray:
    return footprint(obj.position[0], obj.position[1], obj.yaw, obj.size[0], obj.size[1])


def separation(a: np.ndarray, b: np.ndarray) -> float:
    """Gap between two convex polygons (m): > 0 apart, <= 0 overlapping (separating axes)."""
    best = -math.inf
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            normal = np.array([-edge[1], edge[0]]) / (np.linalg.norm(edge) + 1e-12)
            pa, pb = a @ normal, b @ normal
            best = max(best, pb.min() - pa.max(), pa.min() - pb.max())
    return float(best)


def half_extent_along(obj: PerceivedObject, direction: np.ndarray) -> float:
    """Half the object's footprint length along a unit direction in the table plane (m)."""
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    ax, ay = np.array([c, s]), np.array([-s, c])
    return abs(float(direction @ ax)) * obj.size[0] / 2 + abs(float(direction @ ay)) * obj.size[1] / 2
