"""The meshcat view of ``sati perceive --show`` (a real meshcat server) and a smoke run of
``sati bench perception`` (figures are not asserted: benchmarks are not timed tests)."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from sati.core import CoreProcess
from sati.perception.synthetic import Camera, Scene, SceneBox, render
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
    assert "synthetic_1" in perception.format(result)


def test_bench_has_each_real_cloud_organized_and_flattened_beside_the_peer() -> None:
    """The issue's benchmark scenes: every shared real cloud as recorded (the organized path)
    and flattened to its finite points (the unorganized path), each with the Open3D peer's
    figures from the same run."""
    pytest.importorskip("open3d", reason="the Open3D peer is not installed")
    from sati.bench import perception

    if not all((SHARED_DATA / f).is_file() for _, f, _ in perception.REAL_PCDS):
        pytest.skip(f"the shared real clouds are absent ({SHARED_DATA} is not mounted)")
    result = perception.run(argparse.Namespace(repeats=1, peer_repeats=1, objects="1", no_peer=False))
    scenes = {s["name"]: s for s in result["scenes"]}
    for name, _, _ in perception.REAL_PCDS:
        assert scenes[f"{name}_org"]["sati"]["method"] == "organized"
        assert scenes[f"{name}_flat"]["sati"]["method"] == "unorganized"
        for layout in ("org", "flat"):
            scene = scenes[f"{name}_{layout}"]
            assert scene["open3d"]["threads_1"]["stages_ms"]["total"]["median"] > 0
            assert scene["speedup_median"]["single_thread"] > 0
