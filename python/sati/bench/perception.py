"""Perception: the core's segment op beside an Open3D pipeline, on the same VGA clouds.

Scenes: synthetic tabletops with 1, 5 and 20 boxes (sati.perception.synthetic, Kinect-like
noise) and PCL's recorded clouds when ../shared/data has them (the stereo mug scene and two
Kinect frames of a floor with a laptop and a box), each real cloud both organized and
flattened to an unorganized cloud of its finite points (the core's second path).
SATI single-threaded (one core process; its timing_ms per stage, plus the client's round trip)
and the peer with one thread (sati.perception.open3d_peer, a persistent worker) are measured
interleaved, in rounds: each round runs, scene after scene, a block of SATI frames and then one
Open3D frame, so both sides of a scene are measured seconds apart under the same machine
conditions throughout the run. Each side's CPU time is recorded beside its wall time (the core
process's over the whole interleaved part, the worker's per frame), so that the run shows that
each really used one core. Then, for information: SATI with kd-tree clustering instead of
organized connected components, with every core (one core process per CPU, frames dealt
round-robin: the throughput of a pipelined sensor stream), and the peer with Open3D's default
(all cores). Box errors are measured the same way for both pipelines.
"""

from __future__ import annotations

import argparse
import os
import threading
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sati.core import CoreProcess
from sati.core.perception_api import Segmentation
from sati.perception.evaluation import WorldBox, box_errors, box_from_axes, quaternion_to_matrix
from sati.perception.open3d_peer import Open3dWorker, run_in_subprocess
from sati.perception.pcd import read_pcd
from sati.perception.synthetic import RenderedScene, render, tabletop

SHARED_DATA = Path(__file__).resolve().parents[3].parent / "shared" / "data"
#: (scene name, file, objects a person counts on the support plane) of the recorded clouds;
#: the floor frames' laptop and box (the cabinet at the image's edge is not counted).
REAL_PCDS = (("real_mug", "table_scene_mug_stereo_textured.pcd", 1),
             ("real_floor_1", "frame_20121214T142256.068683.pcd", 2),
             ("real_floor_2", "frame_20121214T142256.332395.pcd", 2))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=int, default=30, help="SATI frames per scene (default 30)")
    parser.add_argument("--peer-repeats", type=int, default=5,
                        help="Open3D frames per scene and mode, and the interleaved rounds (default 5)")
    parser.add_argument("--objects", default="1,5,20", help="synthetic scenes' object counts (default 1,5,20)")
    parser.add_argument("--no-peer", action="store_true", help="skip the Open3D pipeline")


def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    return {"median": round(float(np.median(a)), 3), "p95": round(float(np.percentile(a, 95)), 3),
            "min": round(float(a.min()), 3)}


def _stage_stats(runs: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    return {k: _stats([r[k] for r in runs]) for k in runs[0]}


class _Frame:
    """One benchmark cloud: sensor-frame xyz/rgb, optional pose and ground truth."""

    def __init__(self, name: str, xyz: np.ndarray, rgb: np.ndarray | None, rendered: RenderedScene | None,
                 true_objects: int | None = None) -> None:
        self.name, self.xyz, self.rgb, self.rendered = name, xyz, rgb, rendered
        self.true_objects = len(rendered.scene.boxes) if rendered is not None else (true_objects or 0)

    def pose_kwargs(self) -> dict[str, Any]:
        if self.rendered is None:
            return {}
        return {"sensor_position": self.rendered.position, "sensor_orientation": self.rendered.orientation}

    def world_points(self) -> np.ndarray:
        """Finite points in the world frame (the sensor frame for the real cloud)."""
        pts = self.xyz[np.isfinite(self.xyz).all(axis=-1)].astype(np.float64)
        if self.rendered is None:
            return pts
        r = quaternion_to_matrix(self.rendered.orientation)
        return pts @ r.T + self.rendered.position


def _frames(object_counts: list[int]) -> list[_Frame]:
    frames = []
    for n in object_counts:
        rendered = render(tabletop(n, seed=n))
        frames.append(_Frame(f"synthetic_{n}", rendered.xyz, rendered.rgb, rendered))
    for name, file, count in REAL_PCDS:
        if not (SHARED_DATA / file).is_file():
            continue
        cloud = read_pcd(SHARED_DATA / file)
        frames.append(_Frame(f"{name}_org", cloud.xyz, cloud.rgb, None, count))
        finite = np.isfinite(cloud.xyz).all(axis=-1)
        flat_rgb = cloud.rgb[finite].reshape(1, -1, 3) if cloud.rgb is not None else None
        frames.append(_Frame(f"{name}_flat", cloud.xyz[finite].reshape(1, -1, 3), flat_rgb, None, count))
    return frames


def _sati_boxes(seg: Segmentation) -> list[WorldBox]:
    return [box_from_axes(o.centroid, quaternion_to_matrix(o.orientation), o.size) for o in seg.objects]


def _sati_frames(core: CoreProcess, frame: _Frame, repeats: int, params: dict[str, Any] | None = None
                 ) -> tuple[list[dict[str, float]], list[float], Segmentation]:
    """`repeats` (>= 1) frames: the core's timing_ms of each, the client's round trips (ms), the last result."""
    runs, trips = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        seg = core.segment(frame.xyz, frame.rgb, params=params, **frame.pose_kwargs())
        trips.append((time.perf_counter() - start) * 1e3)
        runs.append(seg.timing_ms)
    return runs, trips, seg


def _warm_up(core: CoreProcess, frame: _Frame, params: dict[str, Any] | None = None) -> None:
    for _ in range(3):  # first-touch allocations in the core
        core.segment(frame.xyz, frame.rgb, params=params, **frame.pose_kwargs())


def _sati_summary(frame: _Frame, runs: list[dict[str, float]], trips: list[float], seg: Segmentation) -> dict[str, Any]:
    out: dict[str, Any] = {"stages_ms": _stage_stats(runs), "roundtrip_ms": _stats(trips), "objects": len(seg.objects),
                           "method": seg.method, "table_angle_to_up_deg": round(float(np.degrees(seg.table.angle_to_up)), 2),
                           "table_normal": [round(float(v), 4) for v in seg.table.normal]}
    if frame.rendered is not None:
        out["box_errors"] = box_errors(frame.rendered.scene.boxes, _sati_boxes(seg)).as_dict()
    else:
        out["object_sizes_m"] = [[round(float(v), 4) for v in o.size] for o in seg.objects]
    return out


def _run_sati(core: CoreProcess, frame: _Frame, repeats: int, params: dict[str, Any] | None = None) -> dict[str, Any]:
    _warm_up(core, frame, params)
    return _sati_summary(frame, *_sati_frames(core, frame, repeats, params))


def _peer_boxes(frame: _Frame, boxes: list[dict[str, Any]]) -> dict[str, Any]:
    """The peer's object count and its box errors (synthetic) or sizes (real)."""
    out: dict[str, Any] = {"objects": len(boxes)}
    if frame.rendered is not None:
        world = [box_from_axes(np.asarray(b["center"]), np.asarray(b["axes"]), np.asarray(b["extent"])) for b in boxes]
        out["box_errors"] = box_errors(frame.rendered.scene.boxes, world).as_dict()
    else:
        out["object_sizes_m"] = [[round(v, 4) for v in sorted(b["extent"], reverse=True)] for b in boxes]
    return out


@dataclass
class _Interleaved:
    """One scene's frames of the interleaved part: SATI's in blocks, one Open3D frame per round."""

    sati_runs: list[dict[str, float]] = field(default_factory=list)
    sati_trips: list[float] = field(default_factory=list)
    sati_block_medians: list[float] = field(default_factory=list)
    peer_runs: list[dict[str, float]] = field(default_factory=list)
    peer_cpu_ms: list[float] = field(default_factory=list)
    peer_boxes: list[dict[str, Any]] = field(default_factory=list)
    last_seg: Segmentation | None = None


def _interleave(core: CoreProcess, worker: Open3dWorker | None, frames: list[_Frame], rounds: int,
                block: int) -> list[_Interleaved]:
    """`rounds` rounds of, per scene, `block` SATI frames then one Open3D frame (none without a worker)."""
    out = [_Interleaved() for _ in frames]
    for _ in range(rounds):
        for frame, acc in zip(frames, out):
            runs, trips, acc.last_seg = _sati_frames(core, frame, block)
            acc.sati_runs += runs
            acc.sati_trips += trips
            acc.sati_block_medians.append(float(np.median([r["total"] for r in runs])))
            if worker is not None:
                peer = worker.run(frame.name)
                acc.peer_runs.append(peer.ms)
                acc.peer_cpu_ms.append(peer.cpu_ms)
                acc.peer_boxes = peer.boxes
    return out


def _single_thread_worker(frames: list[_Frame]) -> Open3dWorker:
    return Open3dWorker({f.name: f.world_points() for f in frames}, threads=1)


def _speedups(acc: _Interleaved) -> dict[str, Any]:
    """Open3D 1 thread / SATI: of the run's medians, and per round (Open3D's frame / SATI's block median)."""
    sati = float(np.median([r["total"] for r in acc.sati_runs]))
    peer = float(np.median([r["total"] for r in acc.peer_runs]))
    per_round = [r["total"] / b for r, b in zip(acc.peer_runs, acc.sati_block_medians)]
    return {"single_thread": round(peer / sati, 1), "single_thread_per_round": round(float(np.median(per_round)), 1),
            "single_thread_rounds": [round(v, 1) for v in per_round]}


def _run_parallel(cores: list[CoreProcess], frame: _Frame, repeats: int) -> dict[str, Any]:
    """Every core process segments its share of `repeats` frames concurrently."""
    latencies: list[float] = []
    lock = threading.Lock()

    def work(core: CoreProcess, n: int) -> None:
        for _ in range(n):
            start = time.perf_counter()
            core.segment(frame.xyz, frame.rgb, **frame.pose_kwargs())
            with lock:
                latencies.append((time.perf_counter() - start) * 1e3)

    share = max(1, repeats // len(cores))
    threads = [threading.Thread(target=work, args=(c, share)) for c in cores]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - start
    return {"processes": len(cores), "frames": len(latencies), "throughput_fps": round(len(latencies) / wall, 2),
            "roundtrip_ms": _stats(latencies)}


def _cpu_per_wall(cpu_ms: list[float], runs: list[dict[str, float]]) -> float:
    """Median over frames of CPU time / wall time: the cores a pipeline kept busy."""
    return round(float(np.median([c / r["total"] for c, r in zip(cpu_ms, runs)])), 2)


def _process_cpu_s(pid: int | None) -> float:
    """CPU time (user + system, every thread) of a process so far, in s (clock-tick resolution)."""
    if pid is None:
        return float("nan")
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _peer_all_cores(frames: list[_Frame], repeats: int) -> dict[str, dict[str, Any]]:
    """Open3D with its default thread count (all cores), in one fresh interpreter: stage figures per scene."""
    worlds = {f.name: f.world_points() for f in frames}
    return {item["name"]: {"stages_ms": _stage_stats(item["runs"]), "cpu_per_wall": _cpu_per_wall(item["cpu_ms"], item["runs"])}
            for item in run_in_subprocess(worlds, repeats, None)}


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Runs the benchmark; returns the figures as a JSON-ready dict (see docs/performance.md)."""
    repeats = getattr(args, "repeats", 30)
    counts = [int(v) for v in str(getattr(args, "objects", "1,5,20")).split(",") if v.strip()]
    frames = _frames(counts)
    result: dict[str, Any] = {
        "machine": {"cpus": os.cpu_count(), "load_average_1min": round(os.getloadavg()[0], 2)},
        "cloud": "640x480 organized (and *_flat: the finite points as one row), float32 xyz + uint8 rgb",
        "scenes": [],
    }
    peer = not getattr(args, "no_peer", False)
    rounds = max(1, getattr(args, "peer_repeats", 5))
    block = max(1, repeats // rounds)
    result["interleaved"] = {"rounds": rounds, "sati_frames_per_round": block, "open3d_frames_per_round": int(peer)}
    with CoreProcess() as core, (_single_thread_worker(frames) if peer else nullcontext()) as worker:
        for frame in frames:
            _warm_up(core, frame)
        cpu0 = _process_cpu_s(core.pid)
        measured = _interleave(core, worker, frames, rounds, block)
        core_cpu_s = _process_cpu_s(core.pid) - cpu0
        trips_s = sum(sum(acc.sati_trips) for acc in measured) / 1e3
        result["sati_core_cpu_per_wall"] = round(core_cpu_s / trips_s, 2)
        for frame, acc in zip(frames, measured):
            assert acc.last_seg is not None
            scene: dict[str, Any] = {"name": frame.name, "true_objects": frame.true_objects,
                                     "sati": _sati_summary(frame, acc.sati_runs, acc.sati_trips, acc.last_seg)}
            if peer:
                scene["open3d"] = {"threads_1": {"stages_ms": _stage_stats(acc.peer_runs), "frames": len(acc.peer_runs),
                                                 "cpu_per_wall": _cpu_per_wall(acc.peer_cpu_ms, acc.peer_runs)},
                                   **_peer_boxes(frame, acc.peer_boxes)}
                scene["speedup_median"] = _speedups(acc)
            result["scenes"].append(scene)
        for frame, scene in zip(frames, result["scenes"]):
            if scene["sati"]["method"] == "organized":
                kd = _run_sati(core, frame, max(3, repeats // 6), params={"clustering": "kdtree"})
                scene["sati_kdtree_clustering"] = {"clustering_ms": kd["stages_ms"]["clustering"],
                                                   "total_ms": kd["stages_ms"]["total"], "objects": kd["objects"]}
    n_cpu = os.cpu_count() or 1
    cores = [CoreProcess() for _ in range(n_cpu)]
    try:
        for frame, scene in zip(frames, result["scenes"]):
            scene["sati_all_cores"] = _run_parallel(cores, frame, repeats)
    finally:
        for c in cores:
            c.close()
    if peer:
        all_cores = _peer_all_cores(frames, rounds)
        for scene in result["scenes"]:
            scene["open3d"]["threads_all"] = all_cores[scene["name"]]
            o3d_all = all_cores[scene["name"]]["stages_ms"]["total"]["median"]
            scene["speedup_median"]["open3d_all_cores_vs_sati_one"] = round(
                o3d_all / scene["sati"]["stages_ms"]["total"]["median"], 1)
    result["load_average_1min_after"] = round(os.getloadavg()[0], 2)
    return result


def format(result: dict[str, Any]) -> str:
    """A side-by-side table of the figures."""
    machine = result["machine"]
    title = (f"perception benchmark, {result['cloud']}, {machine['cpus']} CPUs, "
             f"load {machine['load_average_1min']} -> {result['load_average_1min_after']}")
    lines = [title]
    il = result.get("interleaved")
    if il:
        lines.append(f"interleaved: {il['rounds']} rounds of, per scene, {il['sati_frames_per_round']} SATI frames then "
                     f"{il['open3d_frames_per_round']} Open3D (1 thread) frame; speedup = ratio of the run's medians, "
                     "per round = median over rounds of Open3D's frame / SATI's block median")
    head = f"{'scene':<19}{'SATI ms med/p95':>18}{'round trip':>12}{'2-core fps':>12}{'kd-tree clust':>15}" \
           f"{'O3D 1T ms':>11}{'O3D all ms':>11}{'speedup':>9}{'per round':>10}{'objects S/O3D/true':>20}"
    lines.append(head)
    for s in result["scenes"]:
        sati = s["sati"]["stages_ms"]["total"]
        o3d = s.get("open3d", {})
        o1 = o3d.get("threads_1", {}).get("stages_ms", {}).get("total", {}).get("median", float("nan"))
        oa = o3d.get("threads_all", {}).get("stages_ms", {}).get("total", {}).get("median", float("nan"))
        speed = s.get("speedup_median", {}).get("single_thread", float("nan"))
        per_round = s.get("speedup_median", {}).get("single_thread_per_round", float("nan"))
        lines.append(
            f"{s['name']:<19}{sati['median']:>9.1f}/{sati['p95']:<8.1f}{s['sati']['roundtrip_ms']['median']:>12.1f}"
            f"{s['sati_all_cores']['throughput_fps']:>12.1f}"
            f"{s.get('sati_kdtree_clustering', {}).get('clustering_ms', {}).get('median', float('nan')):>15.1f}"
            f"{o1:>11.1f}{oa:>11.1f}{speed:>8.1f}x{per_round:>9.1f}x{s['sati']['objects']:>10}/{o3d.get('objects', '-')}/{s['true_objects']}"
        )
    cores = f"cores used (CPU time / wall time): SATI's core process {result.get('sati_core_cpu_per_wall', float('nan')):.2f}"
    peer_cores = [(s["name"], s["open3d"]["threads_1"]["cpu_per_wall"]) for s in result["scenes"] if "open3d" in s]
    if peer_cores:
        cores += ", Open3D 1 thread " + ", ".join(f"{n} {v:.2f}" for n, v in peer_cores)
    lines.append(cores)
    lines.append("")
    lines.append("SATI stage medians (ms): " + "; ".join(
        f"{s['name']}: " + ", ".join(f"{k} {v['median']:.1f}" for k, v in s["sati"]["stages_ms"].items())
        for s in result["scenes"]))
    for s in result["scenes"]:
        if "box_errors" in s["sati"]:
            e, o = s["sati"]["box_errors"], s.get("open3d", {}).get("box_errors")
            line = (f"{s['name']} box errors max (centre cm / yaw deg / size cm): SATI "
                    f"{e['centroid_max'] * 100:.1f} / {np.degrees(e['yaw_max']):.1f} / {e['size_max'] * 100:.1f}"
                    f" (matched {e['matched']}, extra {e['extra']})")
            if o:
                line += (f"; Open3D {o['centroid_max'] * 100:.1f} / {np.degrees(o['yaw_max']):.1f} / "
                         f"{o['size_max'] * 100:.1f} (matched {o['matched']}, extra {o['extra']})")
            lines.append(line)
    return "\n".join(lines)

