"""The page in a real headless Chromium against a Session-shaped fake (no core, no physics):
rendering, picking, menus, target marker, dialogs, toggles, preview, stop."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from gui.fake_session import REACH_X, FakeSession
from gui.gui_support import (
    click_object,
    drag_marker_to,
    open_page,
    screenshot,
    wait_objects,
    wait_state,
)
from sati.gui import GuiParams, GuiServer

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def fake() -> FakeSession:
    return FakeSession(motion_s=0.8)


@pytest.fixture(scope="module")
def server(fake: FakeSession) -> Iterator[GuiServer]:
    dut = GuiServer(fake, GuiParams(port=0)).start_in_thread()
    yield dut
    dut.shutdown()


@pytest.fixture(scope="module")
def shared_page(browser, server: GuiServer):
    """One page for the module (loading the robot meshes takes seconds in software WebGL)."""
    p = open_page(browser, server.url)
    yield p
    p.context.close()


@pytest.fixture()
def page(shared_page, fake: FakeSession):
    """The shared page with a fresh scene and no dialog open."""
    fake.motion_s = 0.8
    fake.reset_scene()
    shared_page.evaluate("window.sati.resetUi()")
    wait_state(shared_page, "ready")
    wait_objects(shared_page, fake)
    yield shared_page
    assert shared_page.errors == [], f"the page threw: {shared_page.errors}"


def test_scene_shows_robot_objects_cloud_and_hull(page) -> None:
    counts = page.evaluate("""() => {
        const v = window.sati.view, n = (p) => { let k = 0; v.node(p).object.traverse((o) => { if (o.isMesh || o.isPoints || o.isLine) k++; }); return k; };
        return {robot: n(["meshcat","sati","robot"]), objects: n(["meshcat","sati","objects"]),
                cloud: n(["meshcat","sati","cloud"]), hull: n(["meshcat","sati","hull"]), table: n(["meshcat","sati","table"])};
    }""")
    assert counts["robot"] >= 22, counts  # 2 x (8 links + hand + 2 fingers) + torso and head
    assert counts["objects"] == 5 and counts["cloud"] == 1 and counts["hull"] == 1 and counts["table"] == 1, counts
    for oid, name in [("obj-1", "red box"), ("obj-2", "green cylinder")]:
        assert page.get_by_test_id(f"label-{oid}").inner_text() == name
    assert page.get_by_test_id("state-badge").inner_text() == "ready"
    assert page.get_by_test_id("control-badge").get_attribute("data-control") == "yes"
    screenshot(page, "01-scene")


def test_toggles_hide_cloud_boxes_and_robot(page) -> None:
    visible = "(p) => window.sati.view.node(p).object.visible"
    for testid, path in [("toggle-cloud", "cloud"), ("toggle-boxes", "objects"), ("toggle-robot", "robot")]:
        page.get_by_test_id(testid).uncheck()
        assert page.evaluate(visible, ["meshcat", "sati", path]) is False
    screenshot(page, "toggles-off")
    for testid, path in [("toggle-cloud", "cloud"), ("toggle-boxes", "objects"), ("toggle-robot", "robot")]:
        page.get_by_test_id(testid).check()
        assert page.evaluate(visible, ["meshcat", "sati", path]) is True


def test_click_opens_menu_and_greys_out_unreachable(page) -> None:
    click_object(page, "obj-1", button="right")
    menu = page.get_by_test_id("action-menu")
    menu.wait_for(state="visible")
    assert [li.get_attribute("data-action") for li in menu.locator("li[data-action]").all()] == ["pick", "push"]
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("menu-pick").get_attribute("data-disabled") is None
    assert "selected" in (page.get_by_test_id("label-obj-1").get_attribute("class") or "")
    page.keyboard.press("Escape")

    click_object(page, "obj-5")
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("menu-pick").get_attribute("data-disabled") == "yes"
    assert page.get_by_test_id("menu-reason-pick").inner_text() == "far purple box is out of reach of both arms"
    screenshot(page, "02-menu-infeasible")
    page.get_by_test_id("menu-pick").click()  # greyed out: nothing happens
    assert page.get_by_test_id("action-menu").is_visible()


def test_pick_subaction_place_by_dragging(page, fake: FakeSession) -> None:
    click_object(page, "obj-1")
    page.get_by_test_id("menu-pick").click()
    popup = page.get_by_test_id("subaction-popup")
    popup.wait_for(state="visible", timeout=30_000)
    assert fake.held is not None and fake.held.id == "obj-1"
    assert page.get_by_test_id("state-badge").inner_text() == "tooled"
    screenshot(page, "03-subaction-popup")
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    drag_marker_to(page, 0.60, 0.05)
    pose = page.evaluate("window.sati.markerPose()")
    # The drag lands within a few pixels: at this distance a pixel is ~2 mm on the table.
    assert abs(pose["x"] - 0.60) < 0.01 and abs(pose["y"] - 0.05) < 0.01, pose
    assert float(page.get_by_test_id("target-x").input_value()) == pytest.approx(pose["x"], abs=1e-3)
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]")
    screenshot(page, "04-place-target")
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "ready")
    placed = next(o for o in fake.objects() if o.id == "obj-1")
    assert placed.position[0] == pytest.approx(pose["x"], abs=1e-6)
    assert placed.position[1] == pytest.approx(pose["y"], abs=1e-6)


def test_ring_rotates_the_target(page) -> None:
    click_object(page, "obj-2")
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    before = page.evaluate("window.sati.markerPose()")
    h = page.evaluate("window.sati.markerHandles()")
    centre, ring = h["disc"], h["ring"]
    # drag the ring point a quarter turn around the centre (in screen space, roughly)
    dx, dy = ring["x"] - centre["x"], ring["y"] - centre["y"]
    page.mouse.move(ring["x"], ring["y"])
    page.mouse.down()
    for k in range(1, 11):
        a = -math.pi / 2 * k / 10
        page.mouse.move(centre["x"] + dx * math.cos(a) - dy * math.sin(a), centre["y"] + dx * math.sin(a) + dy * math.cos(a))
    page.mouse.up()
    after = page.evaluate("window.sati.markerPose()")
    assert after["x"] == pytest.approx(before["x"], abs=1e-9) and after["y"] == pytest.approx(before["y"], abs=1e-9)
    turned = math.atan2(math.sin(after["yaw"] - before["yaw"]), math.cos(after["yaw"] - before["yaw"]))
    assert abs(turned) > math.radians(30), (before, after)
    assert page.get_by_test_id("target-yaw").input_value() == f"{math.degrees(after['yaw']):.1f}"
    page.get_by_test_id("cancel-button").click()
    assert not page.get_by_test_id("target-dialog").is_visible()


def test_out_of_reach_target_shows_error_and_keeps_scene(page, fake: FakeSession) -> None:
    before = {o.id: o.position for o in fake.objects()}
    click_object(page, "obj-3")
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    page.get_by_test_id("target-x").fill(str(REACH_X + 0.05))
    page.get_by_test_id("target-x").dispatch_event("change")
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=no]")
    page.get_by_test_id("confirm-button").click()
    page.get_by_test_id("error-window").wait_for(state="visible")
    assert "out of reach" in page.get_by_test_id("error-message").inner_text()
    screenshot(page, "05-error-window")
    assert {o.id: o.position for o in fake.objects()} == before
    assert page.get_by_test_id("state-badge").inner_text() == "ready"
    assert page.locator("[data-testid=log-entry].log-error").count() >= 1
    page.get_by_test_id("error-close").click()


def test_preview_ghost_plays_and_stop_interrupts(page, fake: FakeSession) -> None:
    fake.motion_s = 20.0  # long enough to press Stop; Stop ends it at once
    page.get_by_test_id("toggle-preview").check()
    click_object(page, "obj-2")
    page.get_by_test_id("menu-pick").click()
    page.wait_for_selector("body[data-preview=playing]")
    screenshot(page, "06-plan-preview")
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "executing")
    page.get_by_test_id("progress").wait_for(state="visible")
    page.get_by_test_id("stop-button").click()
    page.get_by_test_id("error-window").wait_for(state="visible")
    assert "stopped" in page.get_by_test_id("error-message").inner_text()
    wait_state(page, "ready")
    assert fake.held is None
    page.get_by_test_id("error-close").click()
    page.get_by_test_id("toggle-preview").uncheck()


def test_stack_offers_two_orientation_ghosts(page, fake: FakeSession) -> None:
    click_object(page, "obj-1")
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=30_000)
    page.get_by_test_id("subaction-stack").click()
    assert "stack on" in page.get_by_test_id("hint").inner_text()
    click_object(page, "obj-3")
    page.get_by_test_id("stack-choice").wait_for(state="visible")
    assert page.evaluate("window.sati.view.overlay.children.filter((c) => c.isMesh).length") == 2
    page.get_by_test_id("stack-orientation-1").check()
    screenshot(page, "08-stack-orientations")
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "ready")
    assert fake.calls[-1] == ("stack", {"on_id": "obj-3", "orientation": 1})
    stacked = next(o for o in fake.objects() if o.id == "obj-1")
    assert stacked.position[2] > 0.79  # on top of the blue box


def test_use_as_tool_targets_the_other_object(page, fake: FakeSession) -> None:
    click_object(page, "obj-4")
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=30_000)
    page.get_by_test_id("subaction-use_as_tool").click()
    click_object(page, "obj-2")
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    assert page.get_by_test_id("target-yaw").is_hidden()  # a tool push sets no yaw
    drag_marker_to(page, 0.55, -0.10)
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "tooled")
    action, args = fake.calls[-1]
    assert action == "use_as_tool" and args["target_id"] == "obj-2" and set(args) == {"target_id", "x", "y"}
    assert abs(args["x"] - 0.55) < 0.01 and abs(args["y"] + 0.10) < 0.01


def test_undo_mid_action_from_the_toolbar(page, fake: FakeSession) -> None:
    fake.motion_s = 20.0
    click_object(page, "obj-1")
    page.get_by_test_id("menu-pick").click()
    wait_state(page, "executing")
    page.get_by_test_id("undo-button").click()
    wait_state(page, "ready")
    assert ("undo", {"during": True}) in fake.calls
    assert fake.held is None
    page.get_by_test_id("error-window").wait_for(state="visible")  # the pick was interrupted
    page.get_by_test_id("error-close").click()
