"""``sati run --cloud`` with PCL's recorded stereo mug scene, in headless Debian Chromium.

What "pick" means with a recorded cloud (issue 10, item 8): the cloud is perceived once by the
real core, the mug's box becomes a simulated twin on the simulated table (plane mapped onto the
table top), and the session perceives that scene with its camera. The test asserts what the
operator sees: exactly one object in the browser, with the size the core measured on the real
cloud (within 2 cm), selectable by a click, whose menu offers Pick with the engine's verdict and
Push as a feasible action. The real mug is 8 cm across, wider than the 7.5 cm the Panda gripper
grasps, so the verdict is a disabled Pick that names the width, as it would be with the robot.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from gui.gui_support import launch_chromium, open_page

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[2]
MUG = REPO.parent / "shared" / "data" / "table_scene_mug_stereo_textured.pcd"
START_TIMEOUT_S = 240
#: The core's measurement of the mug's box on the real cloud (sensor frame), cm.
SIZE_TOL_M = 0.02


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def real_mug_box() -> np.ndarray:
    """The mug's box size (x, y, z) as the core measures it on the recorded cloud."""
    if not MUG.exists():
        pytest.skip(f"{MUG} is absent (the shared real clouds are not on this machine)")
    from sati.core import CoreProcess, find_core_binary
    from sati.perception.pcd import read_pcd

    try:
        find_core_binary()
    except Exception as e:  # noqa: BLE001
        pytest.skip(f"no sati-core binary: {e}")
    cloud = read_pcd(MUG)
    with CoreProcess() as core:
        seg = core.segment(cloud.xyz, cloud.rgb)
    assert len(seg.objects) == 1, "the reference segmentation of the mug scene changed"
    return np.asarray(seg.objects[0].size)


@pytest.fixture(scope="module")
def run_url(real_mug_box) -> Iterator[str]:
    """``sati run --cloud MUG`` as a user starts it; yields the GUI URL it prints."""
    env = dict(os.environ, SATI_TOKEN="cloudtest", PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "sati.cli.main", "run", "--cloud", str(MUG), "--no-browser", "--fast",
         "--port", str(_free_port())],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, cwd=REPO)
    url, lines = None, []
    try:
        assert proc.stdout is not None
        for line in proc.stdout:  # returns when the process ends or prints the URL
            lines.append(line)
            m = re.search(r"the GUI is at (\S+)", line)
            if m:
                url = m.group(1)
                break
        assert url is not None, "sati run --cloud printed no URL:\n" + "".join(lines)
        assert any("box" in ln or "cylinder" in ln for ln in lines), "".join(lines)
        yield url
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def page(run_url) -> Iterator:
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = launch_chromium(p)
        pg = open_page(browser, run_url)
        pg.wait_for_function("() => window.sati.objects().length > 0", timeout=START_TIMEOUT_S * 1000)
        yield pg
        browser.close()


def test_the_recorded_mug_is_one_object_of_its_measured_size(page, real_mug_box) -> None:
    objects = page.evaluate("() => window.sati.objects()")
    assert len(objects) == 1, objects
    size = np.asarray(objects[0]["size"], dtype=float)
    # Footprint axes may swap (major/minor of a near-square); the height is the third.
    assert abs(size[2] - real_mug_box[2]) < SIZE_TOL_M, (size, real_mug_box)
    assert np.allclose(sorted(size[:2]), sorted(real_mug_box[:2]), atol=SIZE_TOL_M), (size, real_mug_box)


def test_the_operator_selects_the_mug_and_is_offered_pick(page) -> None:
    obj = page.evaluate("() => window.sati.objects()")[0]
    pos = page.evaluate("(id) => window.sati.screenPositionOf(id)", obj["id"])
    assert pos is not None and pos["visible"], f"the mug is not on screen: {pos}"
    page.mouse.click(pos["x"], pos["y"])
    page.wait_for_selector("#action-menu[data-checked=yes]", timeout=60_000)
    assert page.locator("#action-menu .header").inner_text() == obj["name"]
    pick = page.get_by_test_id("menu-pick")
    assert pick.count() == 1
    push = page.get_by_test_id("menu-push")
    assert push.get_attribute("data-disabled") is None, "push is not offered for the mug"
    if min(obj["size"][:2]) > 0.075:
        assert pick.get_attribute("data-disabled") == "yes"
        assert "wide" in page.get_by_test_id("menu-reason-pick").inner_text()
    else:
        assert pick.get_attribute("data-disabled") is None


#: The viewer's cloud points compared with the recorded cloud (a prefix of the drawn subset).
CLOUD_SAMPLE = 300
_VIEWER_CLOUD_JS = """(n) => {
  const node = window.sati.view.node(["meshcat", "sati", "cloud"]);
  let points = null;
  if (node && node.object) node.object.traverse((c) => { if (c.isPoints) points = c; });
  if (!points) return null;
  const p = points.geometry.attributes.position.array, c = points.geometry.attributes.color.array;
  return {count: p.length / 3, xyz: Array.from(p.slice(0, 3 * n)), rgb: Array.from(c.slice(0, 3 * n))};
}"""


@pytest.fixture(scope="module")
def recorded_world_cloud(real_mug_box) -> tuple[np.ndarray, np.ndarray]:
    """The recorded cloud in the simulated world, as ``sati run --cloud`` maps it."""
    from sati.core import CoreProcess
    from sati.perception.recorded_scene import recorded_scene

    with CoreProcess() as core:
        return recorded_scene(core, MUG).world_cloud()


def test_the_viewer_shows_the_recorded_cloud_in_its_colours(page, recorded_world_cloud) -> None:
    """Each drawn point is a point of the recorded file (within 1 mm, mapped into the world)
    with that point's colour: the operator sees the real scene, not the simulated camera's."""
    page.wait_for_function(f"() => ({_VIEWER_CLOUD_JS})(1) !== null", timeout=60_000)
    drawn = page.evaluate(_VIEWER_CLOUD_JS, CLOUD_SAMPLE)
    world, rgb = recorded_world_cloud
    assert drawn["count"] >= min(20000, len(world) // 2), drawn["count"]
    xyz = np.asarray(drawn["xyz"], dtype=np.float64).reshape(-1, 3)
    colours = np.asarray(drawn["rgb"], dtype=np.float64).reshape(-1, 3)
    for p, c in zip(xyz, colours, strict=True):
        d = np.linalg.norm(world - p, axis=1)
        k = int(np.argmin(d))
        assert d[k] < 1e-3, f"drawn point {p} is {d[k]:.3f} m from every recorded point"
        assert np.allclose(c * 255.0, rgb[k], atol=2.0), (c * 255.0, rgb[k])
