"""The meshcat view of ``sati perceive --show`` (a real meshcat server) and a smoke run of
``sati bench perception`` (figures are not asserted: benchmarks are not timed tests)."""

from __future__ import annotations

import argparse
import os
import signal

import numpy as np
import pytest

from sati.core import CoreProcess
from sati.perception.synthetic import Camera, Scene, SceneBox, render, tabletop
from testsupport import SHARED_DATA


def test_show_draws_cloud_hull_and_labelled_boxes(core: CoreProcess) -> None:
    meshcat = pytest.importorskip("meshcat")
    from sati.perception.show import box_transform, draw

    scene = render(Scene(camera=Camera(width=320, height=240, fx=262.5, fy=262.5, cx=159.5, cy=119.5),
                         boxes=(SceneBox(0.0, 0.0, 0.4, 0.14, 0.08, 0.1),), seed=9))
    seg = core.segment(scene.xyz, scene.rgb, params={"min_cluster_size": 100})
    assert len(seg.objects) == 1
    vis = meshcat.Visualizer()
    try:
        draw(vis, scene.xyz, scene.rgb, seg)  # every command is accepted by the real server
    finally:
        vis.window.server_proc.kill()
        vis.window.server_proc.wait()
    t = box_transform(seg.objects[0].centroid, seg.objects[0].orientation)
    np.testing.assert_allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(t[:3, 3], seg.objects[0].centroid)


def test_bench_runs_and_reports_both_sides() -> None:
    from sati.bench import perception

    args = argparse.Namespace(repeats=2, peer_repeats=1, objects="1", no_peer=True)
    result = perception.run(args)
    first = result["scenes"][0]
    assert first["name"] == "synthetic_1"
    assert first["sati"]["objects"] == 1
    assert {"median", "p95"} <= set(first["sati"]["stages_ms"]["total"])
    assert first["sati_all_cores"]["frames"] >= 1
    assert "open3d" not in first and result["interleaved"]["open3d_frames_per_round"] == 0
    assert "synthetic_1" in perception.format(result)


def test_bench_has_each_real_cloud_organized_and_flattened_beside_the_peer() -> None:
    """The issue's benchmark scenes: every shared real cloud as recorded (the organized path)
    and flattened to its finite points (the unorganized path), each with the Open3D peer's
    figures from the same run."""
    pytest.importorskip("open3d", reason="the Open3D peer is not installed")
    from sati.bench import perception

    if not all((SHARED_DATA / f).is_file() for _, f, _ in perception.REAL_PCDS):
        pytest.skip(f"the shared real clouds are absent ({SHARED_DATA} is not mounted)")
    rounds = 2
    result = perception.run(argparse.Namespace(repeats=4, peer_repeats=rounds, objects="1", no_peer=False))
    # Interleaved: every scene has one Open3D (1 thread) frame per round, beside a block of SATI frames.
    assert result["interleaved"] == {"rounds": rounds, "sati_frames_per_round": 2, "open3d_frames_per_round": 1}
    scenes = {s["name"]: s for s in result["scenes"]}
    for scene in scenes.values():
        assert scene["open3d"]["threads_1"]["frames"] == rounds
        assert len(scene["speedup_median"]["single_thread_rounds"]) == rounds
        assert scene["speedup_median"]["single_thread_per_round"] > 0
        assert scene["open3d"]["threads_all"]["stages_ms"]["total"]["median"] > 0
    assert "per round" in perception.format(result)
    for name, _, _ in perception.REAL_PCDS:
        assert scenes[f"{name}_org"]["sati"]["method"] == "organized"
        assert scenes[f"{name}_flat"]["sati"]["method"] == "unorganized"
        for layout in ("org", "flat"):
            scene = scenes[f"{name}_{layout}"]
            assert scene["open3d"]["threads_1"]["stages_ms"]["total"]["median"] > 0
            assert scene["speedup_median"]["single_thread"] > 0


def _table_with_block() -> np.ndarray:
    """World-frame points: a 1 m table at z = 0 and a solid 10 x 10 x 5 cm block 3 cm above it (5 mm grid)."""
    g = np.arange(-0.5, 0.5, 0.005)
    x, y = np.meshgrid(g, g)
    table = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    b = np.arange(0.0, 0.1, 0.005)
    bx, by, bz = np.meshgrid(b, b, np.arange(0.03, 0.08, 0.005))
    return np.vstack([table, np.column_stack([bx.ravel(), by.ravel(), bz.ravel()])])


def test_open3d_worker_with_one_thread_keeps_to_one_core() -> None:
    """The benchmark's "Open3D, 1 thread" peer really runs on one core: its CPU time per frame is
    about its wall time. Open3D 0.19+ parallelises with TBB, which ignores OMP_NUM_THREADS: with
    that variable alone the peer kept 1.4-1.65 cores busy on this frame, 1.8 on a real floor."""
    pytest.importorskip("open3d", reason="the Open3D peer is not installed")
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU: a second thread could not show")
    from sati.perception.evaluation import quaternion_to_matrix
    from sati.perception.open3d_peer import Open3dWorker

    # The benchmark's synthetic_1 frame, in the world frame (without the limit: 1.4-1.65 cores).
    rendered = render(tabletop(1, seed=1))
    points = rendered.xyz[np.isfinite(rendered.xyz).all(axis=-1)].astype(np.float64)
    world = points @ quaternion_to_matrix(rendered.orientation).T + rendered.position
    with Open3dWorker({"tabletop": world}, threads=1, frame_timeout=120.0) as dut:
        frames = [dut.run("tabletop") for _ in range(3)]
    ratios = sorted(f.cpu_ms / f.ms["total"] for f in frames)
    assert ratios[1] < 1.2, f"the 1-thread peer kept {ratios[1]:.2f} cores busy"


def test_open3d_worker_serves_frames_and_fails_clearly() -> None:
    """The benchmark's persistent Open3D worker runs one frame per request, refuses an unknown
    scene with a clear error and keeps serving, and a worker that died gives a RuntimeError
    (not a hang), its process reaped."""
    pytest.importorskip("open3d", reason="the Open3D peer is not installed")
    from sati.perception.open3d_peer import Open3dWorker

    with Open3dWorker({"table": _table_with_block()}, threads=1, frame_timeout=120.0) as dut:
        ms, boxes, _ = dut.run("table")
        assert ms["total"] > 0 and len(boxes) == 1
        np.testing.assert_allclose(sorted(boxes[0]["extent"]), [0.045, 0.095, 0.095], atol=0.01)
        with pytest.raises(RuntimeError, match="no frame named 'nowhere'"):
            dut.run("nowhere")
        assert len(dut.run("table")[1]) == 1
        pid = dut.pid
        os.kill(pid, signal.SIGKILL)
        with pytest.raises(RuntimeError, match="the Open3D worker exited"):
            dut.run("table")
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # reaped, not a zombie
