"""Bad input to ``sati perceive``: one line on stderr, exit code 2, never a traceback; memory
bounded by the file; SIGTERM during --show leaves nothing running."""

from __future__ import annotations

import os
import select
import signal
import struct
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from sati.perception.pcd import PcdError, read_pcd, write_pcd
from sati.perception.synthetic import Camera, Scene, SceneBox, render
from testsupport import REPO, wait_until


def _sati(*argv: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "python") + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "sati.cli.main", *argv], capture_output=True, text=True,
                          timeout=120, env=env, check=False)


def _header(width: int | str, height: int | str, data: str = "binary", fields: str = "x y z", size: str = "4 4 4",
            types: str = "F F F", count: str = "1 1 1", points: int | str | None = None) -> bytes:
    points = points if points is not None else (int(width) * int(height) if str(width).lstrip("-").isdigit()
                                               and str(height).lstrip("-").isdigit() else 0)
    return (f"VERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {types}\nCOUNT {count}\nWIDTH {width}\n"
            f"HEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n").encode()


def _huge_compressed() -> bytes:
    """188 bytes announcing 4 GB of decompressed data (a 357913941-point XYZ cloud: 12 bytes a point)."""
    header = _header(357913941, 1, "binary_compressed")
    body = struct.pack("<II", 8, 357913941 * 12) + bytes(range(8))
    data = header + body
    return data + b"\0" * max(0, 188 - len(data))


CASES = {
    "zero_size": (_header(0, 0), "the cloud has no points"),
    "negative_width": (_header(-640, 480, points=-307200), "must not be negative"),
    "negative_height": (_header(640, -1, points=-640), "must not be negative"),
    "no_data_line": (b"VERSION 0.7\nFIELDS x y z\nWIDTH 2\n", "no DATA line"),
    "not_a_number": (_header("abc", 1), "malformed PCD header"),
    "truncated_binary": (_header(100, 100) + b"\0" * 100, "binary data has 100 bytes"),
    "huge_compressed": (_huge_compressed(), "announces 4294967292 bytes from 8 compressed bytes"),
    "lying_uncompressed_size": (_header(4, 4, "binary_compressed") + struct.pack("<II", 4, 999) + b"\0\0\0\0",
                                "announces 999 uncompressed bytes"),
    "zero_count": (_header(4, 4, count="1 0 1"), "every SIZE and COUNT must be at least 1"),
    "ascii_garbage": (_header(2, 1, "ascii") + b"1 2 3\nfoo bar baz\n", "not a number"),
    "unknown_type": (_header(2, 1, types="F F X") + b"\0" * 24, "unsupported TYPE X"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_file_is_one_line_and_exit_2(tmp_path: Path, case: str) -> None:
    data, words = CASES[case]
    path = tmp_path / f"{case}.pcd"
    path.write_bytes(data)
    proc = _sati("perceive", str(path))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"sati perceive: {path}: ") and words in lines[0], lines[0]
    assert "Traceback" not in proc.stderr


def test_4gb_header_is_refused_with_bounded_memory(tmp_path: Path) -> None:
    path = tmp_path / "huge.pcd"
    path.write_bytes(_huge_compressed())
    assert path.stat().st_size == 188
    tracemalloc.start()
    try:
        with pytest.raises(PcdError, match="more than LZF can encode"):
            read_pcd(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 100 * 2**20, f"reading a 188-byte file peaked at {peak / 2**20:.0f} MB"


def test_tiny_and_very_wide_clouds_are_answered_not_crashed(tmp_path: Path) -> None:
    tiny = tmp_path / "tiny.pcd"
    write_pcd(tiny, np.zeros((2, 2, 3), np.float32))
    proc = _sati("perceive", str(tiny))
    assert "Traceback" not in proc.stderr
    assert proc.returncode == 1 and "no table" in proc.stdout  # 4 points are not 5 % of anything useful
    wide = tmp_path / "wide.pcd"
    x = np.linspace(-1, 1, 9000, dtype=np.float32)
    write_pcd(wide, np.stack([x, np.full_like(x, 0.5), np.full_like(x, 1.0)], axis=-1).reshape(1, 9000, 3))
    proc = _sati("perceive", str(wide))
    assert "Traceback" not in proc.stderr
    assert proc.returncode in (0, 1), proc.stderr  # a line of points: a plane or no table, never an error


def test_all_nan_cloud_is_bad_input(tmp_path: Path) -> None:
    path = tmp_path / "nan.pcd"
    write_pcd(path, np.full((8, 8, 3), np.nan, np.float32))
    proc = _sati("perceive", str(path))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "no finite point" in proc.stderr


def test_bad_up_and_empty_folder_exit_2(tmp_path: Path) -> None:
    proc = _sati("perceive", str(tmp_path), "--up", "0,0,0")
    assert proc.returncode == 2 and "--up needs three finite numbers" in proc.stderr
    proc = _sati("perceive", str(tmp_path))
    assert proc.returncode == 2 and "the folder holds no .pcd file" in proc.stderr


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out.extend(int(v) for v in text)
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigterm_during_show_leaves_nothing_running(tmp_path: Path) -> None:
    pytest.importorskip("meshcat")
    scene = render(Scene(camera=Camera(width=320, height=240, fx=262.5, fy=262.5, cx=159.5, cy=119.5),
                         boxes=(SceneBox(0.0, 0.0, 0.4, 0.14, 0.08, 0.1),), seed=9))
    path = tmp_path / "scene.pcd"
    write_pcd(path, scene.xyz, scene.rgb)
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "python") + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen([sys.executable, "-m", "sati.cli.main", "perceive", str(path), "--show",
                             "--param", "min_cluster_size=100"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        deadline, served = time.monotonic() + 60, False
        while not served and time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stderr], [], [], 1.0)
            if ready:
                served = proc.stderr.readline().startswith("meshcat: ")
            assert proc.poll() is None, "sati perceive --show exited early"
        assert served, "no meshcat URL within 60 s"
        children = _children(proc.pid)
        assert children, "the meshcat server is not a child of sati perceive"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 143
        assert wait_until(lambda: not any(_running(c) for c in children), timeout=10.0), children
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
