"""Up from a PCD file's VIEWPOINT, for ``sati perceive`` (the op's ``up``)."""

from __future__ import annotations

import numpy as np

from sati.perception.evaluation import quaternion_to_matrix

#: PCL's camera grabbers write this orientation (180 deg about x: qw 0, qx 1) to mean "an
#: optical frame (y down), shown upright": it says nothing about gravity beyond the optical
#: convention, so it is treated like the identity.
PCL_OPTICAL_FLIP = (0.0, 1.0, 0.0, 0.0)


def viewpoint_up(viewpoint: tuple[float, ...]) -> np.ndarray | None:
    """Up in the sensor frame from a VIEWPOINT (tx ty tz qw qx qy qz): the viewpoint's rotation
    is read as the sensor's orientation in a world with z up, so up = R^T (0, 0, 1).

    Returns:
        None when the orientation is the identity or PCL's optical flip (the caller then falls
        back to the optical-frame convention) or not a unit quaternion.
    """
    qw, qx, qy, qz = (float(v) for v in viewpoint[3:7])
    q = np.array([qx, qy, qz, qw])
    norm = float(np.linalg.norm(q))
    if not np.isfinite(norm) or abs(norm - 1.0) > 1e-3:
        return None
    q /= norm
    for ref in ((1.0, 0.0, 0.0, 0.0), PCL_OPTICAL_FLIP):  # (qw, qx, qy, qz)
        if abs(abs(float(np.dot(q, (ref[1], ref[2], ref[3], ref[0])))) - 1.0) < 1e-6:
            return None
    return quaternion_to_matrix(q).T @ np.array([0.0, 0.0, 1.0])
