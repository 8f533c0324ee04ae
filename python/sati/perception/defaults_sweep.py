"""How the segment op's defaults were chosen: every candidate setting on the recorded clouds
(and their rolled and thinned variations) and on synthetic tabletops, judged by the reference
RANSAC plane and the ground-truth boxes; run ``python -m sati.perception.defaults_sweep``
(docs/perception.md keeps the table it printed)."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from sati.core import CoreProcess
from sati.errors import CoreError
from sati.perception.evaluation import (
    angle_deg,
    box_errors,
    box_from_axes,
    quaternion_to_matrix,
    ransac_plane,
)
from sati.perception.pcd import read_pcd
from sati.perception.synthetic import render, tabletop
from sati.perception.viewpoint import viewpoint_up

SHARED_DATA = Path(__file__).resolve().parents[3].parent / "shared" / "data"
REAL = ("table_scene_mug_stereo_textured.pcd", "frame_20121214T142256.068683.pcd", "frame_20121214T142256.332395.pcd")
#: The candidates: name -> params (the defaults, decimation 4, are the empty map; rows that
#: name decimation 4 keep it should the default change).
CANDIDATES: dict[str, dict[str, Any]] = {
    "covariance_matrix, smoothing 20 (default)": {},
    "covariance_matrix, decimation 5, smoothing 25": {"plane_decimation": 5, "normal_smoothing_size": 25.0},
    "covariance_matrix, decimation 5, smoothing 20": {"plane_decimation": 5, "normal_smoothing_size": 20.0},
    "covariance_matrix, decimation 6, smoothing 20": {"plane_decimation": 6, "normal_smoothing_size": 20.0},
    "average_3d_gradient, smoothing 20": {"plane_decimation": 4, "normal_method": "average_3d_gradient"},
    "average_3d_gradient, smoothing 10": {"plane_decimation": 4, "normal_method": "average_3d_gradient", "normal_smoothing_size": 10.0},
    "average_3d_gradient, smoothing 30": {"plane_decimation": 4, "normal_method": "average_3d_gradient", "normal_smoothing_size": 30.0},
    "covariance_matrix, smoothing 30": {"plane_decimation": 4, "normal_method": "covariance_matrix", "normal_smoothing_size": 30.0},
    "average_depth_change": {"plane_decimation": 4, "normal_method": "average_depth_change"},
    "average_3d_gradient, angular 0.1, curvature 0.02": {"plane_decimation": 4, "normal_method": "average_3d_gradient",
                                                          "plane_angular_threshold": 0.1, "plane_max_curvature": 0.02},
    "average_3d_gradient, angular 0.05": {"plane_decimation": 4, "normal_method": "average_3d_gradient", "plane_angular_threshold": 0.05},
    "average_3d_gradient, decimation 2": {"normal_method": "average_3d_gradient", "plane_decimation": 2},
}


def _variants(xyz: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The cloud as recorded, rolled 20 deg about the optical axis, and with 30 % of its points
    dropped; each with the rotation back to the recorded frame."""
    a = math.radians(20.0)
    r = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    thinned = xyz.copy()
    thinned[np.random.default_rng(3).random(xyz.shape[:2]) < 0.3] = np.nan
    return {"recorded": (xyz, np.eye(3)), "rolled": ((xyz.reshape(-1, 3) @ r.T).reshape(xyz.shape).astype(np.float32), r.T),
            "thinned": (thinned, np.eye(3))}


def _real(core: CoreProcess, params: dict[str, Any]) -> dict[str, Any]:
    worst, misses, times = 0.0, [], []
    for name in REAL:
        if not (SHARED_DATA / name).is_file():
            continue
        cloud = read_pcd(SHARED_DATA / name)
        finite = cloud.xyz[np.isfinite(cloud.xyz).all(axis=-1)].astype(float)
        reference = ransac_plane(finite, up=np.array([0.0, -1.0, 0.0]))
        for variant, (xyz, back) in _variants(cloud.xyz).items():
            up = viewpoint_up(cloud.viewpoint) if variant != "rolled" else None
            try:
                seg = core.segment(xyz, cloud.rgb, params=params, up=up)
            except CoreError as e:
                misses.append(f"{name[:12]} {variant}: {e.code}")
                worst = 90.0
                continue
            times.append(seg.timing_ms["total"])
            err = angle_deg(back @ seg.table.normal, reference)
            offset = abs(reference[:3] @ (back @ seg.table.centroid) + reference[3])
            worst = max(worst, err if offset < 0.03 else 90.0)
            heights = sorted(float(o.size[2]) for o in seg.objects)
            want = (0.10,) if name.startswith("table") else (0.09, 0.24)
            for h in want:
                if not any(abs(v - h) < 0.03 for v in heights):
                    misses.append(f"{name[:12]} {variant}: no {h * 100:.0f} cm object")
    return {"worst_plane_error_deg": round(worst, 2), "misses": misses,
            "median_ms": round(float(np.median(times)), 2) if times else None}


def _synthetic(core: CoreProcess, params: dict[str, Any]) -> dict[str, Any]:
    worst_size, worst_centre, unmatched = 0.0, 0.0, 0
    for n in (1, 5, 20):
        rendered = render(tabletop(n, seed=n))
        try:
            seg = core.segment(rendered.xyz, rendered.rgb, params=params, sensor_position=rendered.position,
                               sensor_orientation=rendered.orientation)
        except CoreError:
            unmatched += n  # no table: every box missed
            continue
        found = [box_from_axes(o.centroid, quaternion_to_matrix(o.orientation), o.size) for o in seg.objects]
        e = box_errors(rendered.scene.boxes, found)
        worst_size, worst_centre = max(worst_size, e.size_max), max(worst_centre, e.centroid_max)
        unmatched += n - e.matched + e.extra
    return {"size_max_cm": round(worst_size * 100, 2), "centre_max_cm": round(worst_centre * 100, 2),
            "unmatched_or_extra": unmatched}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = []
    with CoreProcess() as core:
        for label, params in CANDIDATES.items():
            start = time.perf_counter()
            rows.append({"candidate": label, "real": _real(core, params), "synthetic": _synthetic(core, params),
                         "wall_s": round(time.perf_counter() - start, 1)})
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print("| candidate | worst plane error, real (deg) | real misses | median ms (real) | synthetic size / centre max (cm) | synthetic unmatched + extra |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        real, syn = r["real"], r["synthetic"]
        print(f"| {r['candidate']} | {real['worst_plane_error_deg']} | {len(real['misses'])}: {'; '.join(real['misses'][:4])} | "
              f"{real['median_ms']} | {syn['size_max_cm']} / {syn['centre_max_cm']} | {syn['unmatched_or_extra']} |")


if __name__ == "__main__":
    main()
