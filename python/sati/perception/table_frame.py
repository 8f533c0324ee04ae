"""The table frame: z along the support plane's normal, x, y in the plane. ``sati perceive``
draws and tracks objects in it (a top-down view, table horizontal)."""

from __future__ import annotations

import numpy as np

from sati.core.perception_api import Segmentation


def table_frame(seg: Segmentation) -> np.ndarray:
    """The 4x4 pose of the table frame in the result's frame (p_result = T p_table).

    Origin: the foot of the result frame's origin on the plane (for a sensor-frame result, the
    point of the plane under the camera, which stays put over a sequence from a still camera;
    the table centroid moves with what is occluded). z: the table normal (up). x: the result
    frame's x projected onto the plane (its y when x is along the normal); y = z x x.
    """
    n = np.asarray(seg.table.normal, dtype=float)
    n = n / np.linalg.norm(n)
    d = float(seg.table.coefficients[3])
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = ref - ref.dot(n) * n
    x /= np.linalg.norm(x)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2] = x, np.cross(n, x), n
    t[:3, 3] = -d * n
    return t


def to_table(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(n, 3) points of the result frame in the table frame."""
    r, t = frame[:3, :3], frame[:3, 3]
    return (np.asarray(points, dtype=float) - t) @ r
