"""The Python pipeline a user would otherwise pick, for the benchmark: Open3D's RANSAC
``segment_plane``, ``cluster_dbscan`` on the points above the plane, and an oriented box
(``get_oriented_bounding_box``) per cluster.

It runs in a worker subprocess so that its thread count can be fixed (Open3D reads
OMP_NUM_THREADS when it loads).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Open3dParams:
    """The peer's settings, matched to SATI's defaults where they mean the same thing."""

    distance_threshold: float = 0.01   #: RANSAC plane inlier distance, m
    ransac_n: int = 3
    num_iterations: int = 1000
    min_height: float = 0.02           #: object band above the plane, m (SATI's object_min_height)
    max_height: float = 0.5
    eps: float = 0.01                  #: DBSCAN neighbourhood, m (SATI's cluster_tolerance)
    min_points: int = 10               #: DBSCAN core-point threshold
    min_cluster_size: int = 300        #: SATI's min_cluster_size


def run_pipeline(points_world: np.ndarray, params: Open3dParams) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """One frame: stage times in ms and the boxes (centre, axes, extent) in the world frame."""
    import open3d as o3d

    t0 = time.perf_counter()
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points_world.astype(np.float64)))
    t1 = time.perf_counter()
    plane, _ = pcd.segment_plane(distance_threshold=params.distance_threshold, ransac_n=params.ransac_n,
                                 num_iterations=params.num_iterations)
    t2 = time.perf_counter()
    normal = np.asarray(plane[:3])
    d = float(plane[3])
    scale = np.linalg.norm(normal)
    if normal[2] < 0:  # RANSAC's sign is arbitrary; objects are on the +z side in the world
        normal, d = -normal, -d
    height = (points_world @ normal + d) / scale
    above = np.flatnonzero((height >= params.min_height) & (height <= params.max_height))
    objects = pcd.select_by_index(above.tolist())
    labels = np.asarray(objects.cluster_dbscan(eps=params.eps, min_points=params.min_points))
    t3 = time.perf_counter()
    boxes = []
    pts = np.asarray(objects.points)
    for label in range(int(labels.max()) + 1 if labels.size else 0):
        members = np.flatnonzero(labels == label)
        if members.size < params.min_cluster_size:
            continue
        obb = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[members])).get_oriented_bounding_box()
        boxes.append({"center": np.asarray(obb.center).tolist(), "axes": np.asarray(obb.R).tolist(),
                      "extent": np.asarray(obb.extent).tolist()})
    t4 = time.perf_counter()
    ms = {"input": (t1 - t0) * 1e3, "plane": (t2 - t1) * 1e3, "clustering": (t3 - t2) * 1e3,
          "boxes": (t4 - t3) * 1e3, "total": (t4 - t0) * 1e3}
    return ms, boxes


def _worker(path: str, repeats: int) -> None:
    """Subprocess entry: frames from an .npz, results as JSON on stdout."""
    data = np.load(path)
    params = Open3dParams(**json.loads(str(data["params"])))
    out = []
    for name in data["names"]:
        frame = data[f"frame_{name}"]
        runs = []
        for _ in range(repeats):
            ms, boxes = run_pipeline(frame, params)
            runs.append(ms)
        out.append({"name": str(name), "runs": runs, "boxes": boxes})
    json.dump(out, sys.stdout)


def run_in_subprocess(frames: dict[str, np.ndarray], repeats: int, threads: int | None,
                      params: Open3dParams | None = None, timeout: float = 1800.0) -> list[dict[str, Any]]:
    """Runs the peer on every frame (world-frame (n, 3) points) in a fresh interpreter.

    Args:
        threads: OMP_NUM_THREADS for Open3D, or None for its default (all cores).

    Raises:
        RuntimeError: the worker failed (Open3D missing: install the ``bench`` extra).
    """
    params = params or Open3dParams()
    with tempfile.TemporaryDirectory(prefix="sati-o3d-") as tmp:
        path = Path(tmp) / "frames.npz"
        arrays = {f"frame_{k}": v for k, v in frames.items()}
        np.savez(path, names=np.array(list(frames)), params=json.dumps(params.__dict__), **arrays)
        env = dict(os.environ)
        if threads is not None:
            env["OMP_NUM_THREADS"] = str(threads)
        code = f"from sati.perception.open3d_peer import _worker; _worker({str(path)!r}, {int(repeats)})"
        proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=timeout,
                              check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"the Open3D worker failed: {proc.stderr.strip()[-2000:]}")
        return json.loads(proc.stdout)
