"""``sati perceive`` as a user runs it: a subprocess with the real core."""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sati.cli.perceive_cmd import parse_params
from sati.perception.pcd import write_pcd
from sati.perception.synthetic import Camera, Scene, SceneBox, render
from testsupport import REPO, shared_data_file


def _sati(*argv: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "python") + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "sati.cli.main", *argv], capture_output=True, text=True,
                          timeout=120, env=env, check=False)


@pytest.fixture(scope="module")
def pcd_file(tmp_path_factory) -> str:
    scene = render(Scene(camera=Camera(distance=1.0), boxes=(SceneBox(0.0, 0.0, 0.3, 0.12, 0.08, 0.1),), seed=2))
    path = tmp_path_factory.mktemp("perceive") / "one_box.pcd"
    write_pcd(path, scene.xyz, scene.rgb, data="binary_compressed")
    return str(path)


def test_json_output_is_the_op_result_with_file_and_track_ids(pcd_file: str) -> None:
    proc = _sati("perceive", pcd_file, "--json", "--param", "return_indices=true")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert set(result) == {"file", "status", "frame", "method", "up", "table", "objects", "timing_ms"}
    assert result["file"] == pcd_file and result["status"] == "ok"
    assert result["frame"] == "sensor" and result["method"] == "organized"
    assert result["up"]["source"] == "optical_convention"
    assert {"angle_to_up", "confidence", "inlier_count"} <= set(result["table"])
    assert len(result["objects"]) == 1
    obj = result["objects"][0]
    assert set(obj) == {"id", "track_id", "centroid", "orientation", "size", "point_count", "mean_color", "indices"}
    assert obj["track_id"] == "obj-1"
    assert len(obj["indices"]) == obj["point_count"]
    np.testing.assert_allclose(sorted(obj["size"][:2], reverse=True), [0.12, 0.08], atol=0.015)


def test_unorganized_file_takes_the_second_path(tmp_path) -> None:
    """A HEIGHT 1 cloud (the finite points of a scene, as after filtering or merging scans) is
    perceived by the unorganized path, named in the result, with the same box."""
    scene = render(Scene(camera=Camera(distance=1.0), boxes=(SceneBox(0.0, 0.0, 0.3, 0.12, 0.08, 0.1),), seed=2))
    ok = np.isfinite(scene.xyz).all(axis=-1)
    path = tmp_path / "flat.pcd"
    write_pcd(path, scene.xyz[ok].reshape(1, -1, 3), scene.rgb[ok].reshape(1, -1, 3), data="binary")
    proc = _sati("perceive", str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["method"] == "unorganized" and len(result["objects"]) == 1
    size = result["objects"][0]["size"]
    np.testing.assert_allclose([*sorted(size[:2], reverse=True), size[2]], [0.12, 0.08, 0.1], atol=0.015)


def test_summary_names_table_and_objects(pcd_file: str) -> None:
    proc = _sati("perceive", pcd_file)
    assert proc.returncode == 0, proc.stderr
    assert "support plane and 1 object(s)" in proc.stdout
    assert "obj-1:" in proc.stdout and "cm" in proc.stdout and "deg from up" in proc.stdout


def test_real_mug_scene_from_the_command_line() -> None:
    path = shared_data_file("table_scene_mug_stereo_textured.pcd")
    proc = _sati("perceive", str(path))
    assert proc.returncode == 0, proc.stderr
    assert "support plane and 1 object(s)" in proc.stdout


def test_bad_param_and_missing_file_exit_2_with_a_reason(pcd_file: str) -> None:
    proc = _sati("perceive", pcd_file, "--param", "plane_decimation=two")
    assert proc.returncode == 2
    assert "plane_decimation needs a int" in proc.stderr
    proc = _sati("perceive", "/nonexistent/cloud.pcd")
    assert proc.returncode == 2
    assert "No such file" in proc.stderr


def test_core_error_is_reported_not_raised(tmp_path) -> None:
    path = tmp_path / "nan.pcd"
    write_pcd(path, np.full((8, 8, 3), np.nan, np.float32))
    proc = _sati("perceive", str(path))
    assert proc.returncode == 2
    assert "invalid_argument" in proc.stderr and "no finite point" in proc.stderr


def test_param_parsing_follows_the_schema() -> None:
    assert parse_params(["plane_decimation=2", "cluster_tolerance=0.02", "clustering=kdtree", "return_indices=yes"]) == {
        "plane_decimation": 2, "cluster_tolerance": 0.02, "clustering": "kdtree", "return_indices": True}
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        parse_params(["nope=1"])
    with pytest.raises(ValueError, match="NAME=VALUE"):
        parse_params(["plane_decimation"])


def test_show_serves_the_scene_until_interrupted(pcd_file: str) -> None:
    """``--show`` starts a meshcat server, serves its page, and stops it on Ctrl+C."""
    import select
    import signal
    import time
    import urllib.request

    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "python") + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen([sys.executable, "-m", "sati.cli.main", "perceive", pcd_file, "--show"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    try:
        url, deadline = None, time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stderr], [], [], 1.0)
            if ready:
                line = proc.stderr.readline()
                if line.startswith("meshcat: "):
                    url = line.split()[1]
            assert proc.poll() is None, "sati perceive --show exited early"
        assert url is not None, "no meshcat URL within 60 s"
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _lines(proc: subprocess.CompletedProcess[str]) -> list[dict]:
    return [json.loads(line) for line in proc.stdout.splitlines() if line.strip()]


def test_a_folder_is_a_sequence_with_stable_ids(tmp_path) -> None:
    """Two frames of a scene whose boxes moved 1 cm: one JSON line each, the same track ids."""
    for k, dx in enumerate((0.0, 0.01)):
        boxes = (SceneBox(-0.15 + dx, 0.0, 0.3, 0.12, 0.08, 0.1, color=(200, 40, 40)),
                 SceneBox(0.15 + dx, 0.05, -0.5, 0.10, 0.06, 0.15, color=(40, 160, 40)))
        scene = render(Scene(camera=Camera(distance=1.1), boxes=boxes, seed=10 + k))
        write_pcd(tmp_path / f"frame_{k}.pcd", scene.xyz, scene.rgb)
    proc = _sati("perceive", str(tmp_path), "--json")
    assert proc.returncode == 0, proc.stderr
    frames = _lines(proc)
    assert [Path(f["file"]).name for f in frames] == ["frame_0.pcd", "frame_1.pcd"]
    by_colour = [{("red" if o["mean_color"][0] > 150 else "green"): o["track_id"] for o in f["objects"]} for f in frames]
    assert by_colour[0] == by_colour[1] and sorted(by_colour[0].values()) == ["obj-1", "obj-2"]


def test_real_sequence_keeps_the_laptop_and_box_ids() -> None:
    frames = [str(shared_data_file(n)) for n in ("frame_20121214T142256.068683.pcd", "frame_20121214T142256.332395.pcd")]
    proc = _sati("perceive", *frames, "--json")
    assert proc.returncode == 0, proc.stderr
    results = _lines(proc)
    assert len(results) == 2

    def named(result: dict) -> dict[str, str]:
        out = {}
        for name, height in (("laptop", 0.24), ("box", 0.09)):
            obj = min(result["objects"], key=lambda o: abs(o["size"][2] - height))
            assert abs(obj["size"][2] - height) < 0.03, [o["size"] for o in result["objects"]]
            out[name] = obj["track_id"]
        return out

    assert named(results[0]) == named(results[1])


def test_png_draws_the_camera_image_and_the_top_down_view(pcd_file: str, tmp_path) -> None:
    import zlib

    out = tmp_path / "scene.png"
    proc = _sati("perceive", pcd_file, "--png", str(out))
    assert proc.returncode == 0, proc.stderr
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (640 + 480, 480)  # the camera image beside a square top-down view
    idat = data[data.index(b"IDAT") + 4:data.index(b"IEND") - 8]
    rows = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(height, 1 + width * 3)[:, 1:].reshape(height, width, 3)
    first_box = np.array([230, 25, 75])  # the palette's first colour: the box outline
    hull = np.array([0, 255, 0])
    for panel in (rows[:, :640], rows[:, 640:]):
        assert (panel == first_box).all(axis=-1).sum() > 100
        assert (panel == hull).all(axis=-1).sum() > 100
