"""From a camera frame to the world model: the core's ``segment`` on the head camera's cloud."""

from __future__ import annotations

from typing import Any

import numpy as np

#: A footprint counts as round when at most this share of its points lie in the box's corner
#: regions (|u| > 0.8 and |v| > 0.8 of the half sizes); a box fills them, a disc leaves them empty.
ROUND_CORNER_SHARE = 0.01


def segment_cloud(core: Any, cloud: Any) -> tuple[dict[str, Any], dict[int, bool], np.ndarray]:
    """Runs ``segment`` on an OrganizedCloud (sensor frame plus camera-to-world pose).

    Returns:
        (the segment result in the world frame, round-footprint flag per object index,
        the cloud's points in the world frame (H, W, 3)).
    """
    height, width = cloud.xyz.shape[:2]
    args = {
        "cloud": {
            "width": int(width), "height": int(height),
            "xyz": np.ascontiguousarray(cloud.xyz, dtype="<f4").tobytes(),
            "rgb": np.ascontiguousarray(cloud.rgb, dtype=np.uint8).tobytes(),
        },
        "sensor_to_world": {"position": [float(v) for v in cloud.position],
                            "orientation": [float(v) for v in cloud.orientation]},
        "params": {"return_indices": True},
    }
    result = core.request("segment", args, timeout=30.0)
    world = cloud.to_world()
    flat = world.reshape(-1, 3)
    rounds = {}
    for i, obj in enumerate(result["objects"]):
        raw = obj.pop("indices", None)
        if raw is None:
            continue
        rounds[i] = is_round(flat[np.frombuffer(raw, dtype="<u4")], obj)
    return result, rounds, world


def is_round(points: np.ndarray, obj: dict[str, Any]) -> bool:
    """Whether an object's points (world frame) leave its box's footprint corners empty."""
    x, y, z, w = obj["orientation"]
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    c, s = np.cos(yaw), np.sin(yaw)
    d = points[:, :2] - np.asarray(obj["centroid"][:2])
    u = (d @ np.array([c, s])) / max(obj["size"][0] / 2, 1e-6)
    v = (d @ np.array([-s, c])) / max(obj["size"][1] / 2, 1e-6)
    if len(points) < 50:
        return False
    corner = (np.abs(u) > 0.8) & (np.abs(v) > 0.8)
    return float(corner.mean()) <= ROUND_CORNER_SHARE
