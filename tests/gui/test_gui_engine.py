"""End to end in a real browser against the real engine: real sati-core, real pybullet.

Pick -> sub-action pop-up -> Place -> drag -> Confirm moves the simulated object there; an
out-of-reach target shows the error window and leaves the scene as it was; malformed
websocket messages leave the server serving.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator

import pytest
from websockets.sync.client import connect

from gui.gui_support import (
    MALFORMED,
    click_object,
    drag_marker_to,
    hello,
    open_page,
    origin_of,
    screenshot,
    wait_objects,
    wait_state,
    ws_url,
)
from sati.gui import GuiParams, GuiServer

pytestmark = [pytest.mark.browser, pytest.mark.slow]

#: Engine tolerances of issue 5 for pick-and-place.
PLACE_TOL_M = 0.02
PLACE_TOL_RAD = math.radians(10)
#: A scene that did not change: every object within this of where it was.
UNCHANGED_TOL_M = 0.005
ACTION_TIMEOUT_MS = 180_000


@pytest.fixture(scope="module")
def session() -> Iterator:
    from sati.core import find_core_binary

    try:
        find_core_binary()
    except Exception as e:  # noqa: BLE001
        pytest.skip(f"no sati-core binary to run the engine against: {e}")
    from sati.engine import Session

    with Session(scene="default", headless=True, seed=0, realtime=False) as s:
        yield s


@pytest.fixture(scope="module")
def server(session) -> Iterator[GuiServer]:
    dut = GuiServer(session, GuiParams(port=0)).start_in_thread()
    yield dut
    dut.shutdown()


@pytest.fixture(scope="module")
def page(browser, server: GuiServer, session):
    p = open_page(browser, server.url)
    wait_objects(p, session)
    yield p
    assert p.errors == [], f"the page threw: {p.errors}"
    p.context.close()


def _by_name(session, name: str):
    return next(o for o in session.objects() if o.name == name)


def _truth(session) -> dict[str, tuple]:
    return {n: session.sim.object_pose(n) for n in session.sim.object_names()}


def _nearest_truth(session, position) -> str:
    return min(session.sim.object_names(),
               key=lambda n: math.dist(session.sim.object_pose(n)[0][:2], position[:2]))


def _yaw(q) -> float:
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def test_pick_then_place_from_the_browser(page, session) -> None:
    screenshot(page, "e2e-00-scene")
    obj = _by_name(session, "blue box")
    truth_name = _nearest_truth(session, obj.position)
    click_object(page, obj.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    screenshot(page, "e2e-01-menu")
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    assert session.held is not None and session.sim.is_held(truth_name)
    screenshot(page, "e2e-02-subaction-popup")
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    target = (0.56, -0.05)
    drag_marker_to(page, *target)
    pose = page.evaluate("window.sati.markerPose()")
    assert math.dist((pose["x"], pose["y"]), target) < 0.01, pose
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]", timeout=60_000)
    screenshot(page, "e2e-03-place-target")
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "executing")
    wait_state(page, "ready", timeout_ms=ACTION_TIMEOUT_MS)
    assert page.get_by_test_id("error-window").is_hidden(), page.get_by_test_id("error-message").inner_text()
    (x, y, _), q = session.sim.object_pose(truth_name)
    assert math.dist((x, y), (pose["x"], pose["y"])) < PLACE_TOL_M
    turned = _yaw(q) - pose["yaw"]
    # a box looks the same turned by 180 degrees
    assert min(abs(math.remainder(turned, math.pi)), 1.0) < PLACE_TOL_RAD
    # the engine re-perceives after the action: the page then shows the box where it now is
    page.wait_for_function("(id) => window.sati.objects().some((o) => o.id === id)", arg=obj.id)
    shown = next(o for o in page.evaluate("window.sati.objects()") if o["id"] == obj.id)
    assert math.dist(shown["position"][:2], (x, y)) < PLACE_TOL_M
    screenshot(page, "e2e-04-placed")


def test_out_of_reach_target_shows_error_and_nothing_moves(page, session) -> None:
    wait_objects(page, session)
    before = _truth(session)
    obj = next(o for o in session.objects() if o.name != "blue box")
    click_object(page, obj.id)
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    drag_marker_to(page, 1.05, obj.position[1])
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=no]", timeout=60_000)
    page.get_by_test_id("confirm-button").click()
    page.get_by_test_id("error-window").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    message = page.get_by_test_id("error-message").inner_text()
    assert obj.name in message, message
    screenshot(page, "e2e-05-error-window")
    wait_state(page, "ready", timeout_ms=ACTION_TIMEOUT_MS)
    after = _truth(session)
    for name, (p, _) in before.items():
        assert math.dist(p, after[name][0]) < UNCHANGED_TOL_M, (name, p, after[name][0])
    page.get_by_test_id("error-close").click()


def test_malformed_messages_leave_the_server_serving(page, server: GuiServer, session) -> None:
    with connect(ws_url(server.url), origin=origin_of(server.url), open_timeout=10) as ws:
        ws.send(hello())
        for raw in [m for m in MALFORMED if not (isinstance(m, str) and len(m) > 4000)]:
            ws.send(raw)
        ws.send(json.dumps({"type": "ping", "t": 2.0}))
        while True:
            raw = ws.recv(timeout=10)
            if isinstance(raw, str) and json.loads(raw)["type"] == "pong":
                break
    # the page is still live: a click still opens a checked menu
    obj = session.objects()[0]
    click_object(page, obj.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]", timeout=60_000)
    page.keyboard.press("Escape")
    assert session.state.value == "ready"
