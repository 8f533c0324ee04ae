"""The Python pipeline a user would otherwise pick, for the benchmark: Open3D's RANSAC
``segment_plane``, ``cluster_dbscan`` on the points above the plane, and an oriented box
(``get_oriented_bounding_box``) per cluster.

It runs in a worker subprocess so that its thread count can be fixed before Open3D starts any
thread (`_worker_env`, `_limit_threads`): either once over every frame (`run_in_subprocess`) or
as a persistent worker that runs one frame per request (`Open3dWorker`), so that the benchmark
can measure it between SATI's frames, under the same conditions. Each frame also reports the
worker's CPU time, so that a run shows how many cores the peer really used.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, NamedTuple, Never, Self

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


class PeerFrame(NamedTuple):
    """One frame of the peer: `run_pipeline`'s stage times (ms) and boxes, and the worker
    process's CPU time over it (ms, every thread: about the total with one thread, up to the
    number of cores times it with all)."""

    ms: dict[str, float]
    boxes: list[dict[str, Any]]
    cpu_ms: float


def _timed_frame(points_world: np.ndarray, params: Open3dParams) -> PeerFrame:
    cpu0 = time.process_time()
    ms, boxes = run_pipeline(points_world, params)
    return PeerFrame(ms, boxes, (time.process_time() - cpu0) * 1e3)


#: The worker's thread limit (unset: Open3D's default, every core).
_THREADS_VAR = "SATI_OPEN3D_THREADS"


def _limit_threads() -> None:
    """Applies the worker's thread limit to Open3D. From 0.19 on Open3D runs its parallel loops
    (segment_plane, cluster_dbscan) with TBB, which ignores OMP_NUM_THREADS: a "1 thread" worker
    used both cores of a 2-core machine (CPU time 1.7 x wall) until the limit was also set here."""
    threads = os.environ.get(_THREADS_VAR)
    if not threads:
        return
    import open3d as o3d

    if hasattr(o3d.utility, "set_max_threads"):  # 0.19+; older builds use OpenMP and its variable
        o3d.utility.set_max_threads(int(threads))


def _worker(path: str, repeats: int) -> None:
    """Subprocess entry: frames from an .npz, results as JSON on stdout."""
    _limit_threads()
    frames, params = _load_frames(path)
    out = []
    for name, frame in frames.items():
        runs, cpu = [], []
        for _ in range(repeats):
            ms, boxes, cpu_ms = _timed_frame(frame, params)
            runs.append(ms)
            cpu.append(cpu_ms)
        out.append({"name": name, "runs": runs, "cpu_ms": cpu, "boxes": boxes})
    json.dump(out, sys.stdout)


def _save_frames(path: Path, frames: dict[str, np.ndarray], params: Open3dParams) -> None:
    """The frames and settings as the .npz a worker reads (`_load_frames`)."""
    arrays = {f"frame_{k}": v for k, v in frames.items()}
    np.savez(path, names=np.array(list(frames)), params=json.dumps(params.__dict__), **arrays)


def _load_frames(path: str) -> tuple[dict[str, np.ndarray], Open3dParams]:
    """What `_save_frames` wrote: the frames by name, in their order, and the settings."""
    data = np.load(path)
    params = Open3dParams(**json.loads(str(data["params"])))
    return {str(n): data[f"frame_{n}"] for n in data["names"]}, params


def _worker_env(threads: int | None) -> dict[str, str]:
    """The worker's environment: with a thread limit, for Open3D (`_limit_threads`, and OpenMP
    in older builds) and for numpy's BLAS (the peer's height test is a matrix product)."""
    env = dict(os.environ)
    if threads is not None:
        for var in (_THREADS_VAR, "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env[var] = str(threads)
    return env


def run_in_subprocess(frames: dict[str, np.ndarray], repeats: int, threads: int | None,
                      params: Open3dParams | None = None, timeout: float = 1800.0) -> list[dict[str, Any]]:
    """Runs the peer on every frame (world-frame (n, 3) points) in a fresh interpreter.

    Args:
        threads: Open3D's thread limit, or None for its default (all cores).

    Returns:
        Per frame: its name, the stage times (ms) and CPU time (ms) of each repeat, the boxes.

    Raises:
        RuntimeError: the worker failed (Open3D missing: install the ``bench`` extra).
    """
    params = params or Open3dParams()
    with tempfile.TemporaryDirectory(prefix="sati-o3d-") as tmp:
        path = Path(tmp) / "frames.npz"
        _save_frames(path, frames, params)
        code = f"from sati.perception.open3d_peer import _worker; _worker({str(path)!r}, {int(repeats)})"
        proc = subprocess.run([sys.executable, "-c", code], env=_worker_env(threads), capture_output=True, text=True,
                              timeout=timeout, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"the Open3D worker failed: {proc.stderr.strip()[-2000:]}")
        return json.loads(proc.stdout)


def _serve(path: str) -> None:
    """Persistent worker entry: frames from an .npz, then one scene name per stdin line and one
    JSON line per frame ({"name", "ms", "boxes", "cpu_ms"} or {"error"}) on the original stdout."""
    _limit_threads()
    import open3d  # noqa: F401  (loaded before "ready", so that no frame is charged for it)

    replies = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # Open3D's own prints go to stderr, never into the replies
    frames, params = _load_frames(path)

    def reply(message: dict[str, Any]) -> None:
        replies.write(json.dumps(message) + "\n")
        replies.flush()

    reply({"ready": True})
    for line in sys.stdin:
        name = line.strip()
        if name not in frames:
            reply({"error": f"no frame named {name!r} (it has {', '.join(frames)})"})
            continue
        frame = _timed_frame(frames[name], params)
        reply({"name": name, "ms": frame.ms, "boxes": frame.boxes, "cpu_ms": frame.cpu_ms})


class Open3dWorker:
    """One Open3D interpreter kept running: the frames are handed over once at the start, then
    `run` measures one frame of `run_pipeline` per call.

    The subprocess is always reaped: by `close` (or leaving the ``with`` block, also on an
    exception) and when the worker fails.
    """

    def __init__(self, frames: dict[str, np.ndarray], threads: int | None = 1, params: Open3dParams | None = None,
                 start_timeout: float = 300.0, frame_timeout: float = 300.0) -> None:
        """Starts the worker and waits until Open3D is loaded.

        Args:
            frames: scene name -> world-frame (n, 3) points.
            threads: Open3D's thread limit, or None for its default (all cores).
            start_timeout: seconds to wait for the worker to load Open3D and the frames.
            frame_timeout: seconds to wait for one frame's reply.

        Raises:
            RuntimeError: the worker did not start (Open3D missing: install the ``bench`` extra).
        """
        self._frame_timeout = frame_timeout
        self._tmp = tempfile.TemporaryDirectory(prefix="sati-o3d-")
        self._replies: queue.Queue[str | None] = queue.Queue()
        try:
            path = Path(self._tmp.name) / "frames.npz"
            _save_frames(path, frames, params or Open3dParams())
            self._stderr: IO[str] = open(Path(self._tmp.name) / "stderr.txt", "w+")  # noqa: SIM115 (closed in close)
            code = f"from sati.perception.open3d_peer import _serve; _serve({str(path)!r})"
            self._proc = subprocess.Popen([sys.executable, "-c", code], env=_worker_env(threads), text=True,
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr)
            threading.Thread(target=self._read_replies, daemon=True).start()
            self._next_reply(start_timeout, "start")
        except BaseException:
            self.close()
            raise

    @property
    def pid(self) -> int:
        """The worker's process id."""
        return self._proc.pid

    def run(self, name: str) -> PeerFrame:
        """One frame of the scene `name`: its stage times (ms) and boxes, as `run_pipeline` gives
        them, and the worker's CPU time over it.

        Raises:
            RuntimeError: the worker has no such scene, died or did not answer in time (it is
                then stopped).
        """
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(name + "\n")
            self._proc.stdin.flush()
        except OSError:
            self._fail("exited")
        reply = self._next_reply(self._frame_timeout, f"frame of {name}")
        if "error" in reply:
            raise RuntimeError(f"the Open3D worker refused the frame: {reply['error']}")
        return PeerFrame(reply["ms"], reply["boxes"], float(reply["cpu_ms"]))

    def close(self) -> None:
        """Stops the worker (end of input, then a kill if it does not leave) and removes its files."""
        proc = getattr(self, "_proc", None)
        if proc is not None:
            if proc.stdin is not None and not proc.stdin.closed:
                try:
                    proc.stdin.close()
                except OSError:  # a broken pipe: the worker is gone (the pipe is closed all the same)
                    pass
            if proc.poll() is None:
                try:
                    proc.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        stderr = getattr(self, "_stderr", None)
        if stderr is not None:
            stderr.close()
        self._tmp.cleanup()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read_replies(self) -> None:
        assert self._proc.stdout is not None
        for line in self._proc.stdout:
            self._replies.put(line)
        self._replies.put(None)

    def _next_reply(self, timeout: float, what: str) -> dict[str, Any]:
        try:
            line = self._replies.get(timeout=timeout)
        except queue.Empty:
            self._fail(f"gave no reply to the {what} within {timeout:g} s")
        if line is None:
            self._fail("exited")
        return json.loads(line)

    def _fail(self, what: str) -> Never:
        """Stops the worker and raises the error, with the end of its stderr."""
        proc = self._proc
        if proc.poll() is None:
            proc.kill()
        code = proc.wait()
        self._stderr.flush()
        self._stderr.seek(0)
        tail = self._stderr.read().strip()[-2000:]
        self.close()
        raise RuntimeError(f"the Open3D worker {what} (exit code {code}){': ' + tail if tail else ''}")
