"""``sati perceive`` as a user runs it: a subprocess with the real core."""

from __future__ import annotations

import json
import os
import subprocess
import sys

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


def test_json_output_is_exactly_the_op_result(pcd_file: str) -> None:
    proc = _sati("perceive", pcd_file, "--json", "--param", "return_indices=true")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert set(result) == {"frame", "table", "objects", "timing_ms"}
    assert result["frame"] == "sensor"
    assert len(result["objects"]) == 1
    obj = result["objects"][0]
    assert set(obj) == {"id", "centroid", "orientation", "size", "point_count", "mean_color", "indices"}
    assert len(obj["indices"]) == obj["point_count"]
    np.testing.assert_allclose(sorted(obj["size"][:2], reverse=True), [0.12, 0.08], atol=0.015)


def test_summary_names_table_and_objects(pcd_file: str) -> None:
    proc = _sati("perceive", pcd_file)
    assert proc.returncode == 0, proc.stderr
    assert "table and 1 object(s)" in proc.stdout
    assert "object 0:" in proc.stdout and "cm" in proc.stdout


def test_real_mug_scene_from_the_command_line() -> None:
    path = shared_data_file("table_scene_mug_stereo_textured.pcd")
    proc = _sati("perceive", str(path))
    assert proc.returncode == 0, proc.stderr
    assert "table and 1 object(s)" in proc.stdout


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
    assert proc.returncode == 1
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
