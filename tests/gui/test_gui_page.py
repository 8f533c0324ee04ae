"""The page in a real headless Chromium against the real engine (real sati-core, real pybullet,
default scene, simulated as fast as it goes): rendering, picking, menus, the target marker,
pick -> place by dragging, stack ghosts, use as a tool, toggles and the plan preview.

One Session, server and page serve the module; ``Session.reset_scene()`` puts the scene back
before every test.
"""

from __future__ import annotations

import math

import pytest

from gui.gui_support import (
    body_of,
    by_name,
    click_object,
    drag_marker_to,
    outcome_of,
    record_states,
    screenshot,
    wait_went_through,
    yaw_of,
)

pytestmark = pytest.mark.browser
SCENE = "default"

#: Engine tolerances of issue 5 for pick-and-place and stacking.
PLACE_TOL_M = 0.02
PLACE_TOL_RAD = math.radians(10)
#: A drag lands within a few pixels: at this distance a pixel is ~2 mm on the table.
DRAG_TOL_M = 0.01
#: Headless actions take 1-5 s of wall time; this is the bound on a stuck one.
ACTION_TIMEOUT_MS = 60_000


def _pick_from_the_menu(page, obj) -> None:
    """Click -> Pick -> the sub-action pop-up (state tooled)."""
    click_object(page, obj.id)
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)


def _confirm_and_wait(page, session, action: str) -> dict:
    """Confirm -> the engine runs ``action`` to its end; returns its result (asserted ok)."""
    with outcome_of(session, action) as outcome:
        page.get_by_test_id("confirm-button").click()
        result = outcome.result(ACTION_TIMEOUT_MS / 1000)
    assert result["ok"], result["error"]
    return result


def test_scene_shows_robot_objects_cloud_and_hull(page, session) -> None:
    counts = page.evaluate("""() => {
        const v = window.sati.view, n = (p) => { let k = 0; v.node(p).object.traverse((o) => { if (o.isMesh || o.isPoints || o.isLine) k++; }); return k; };
        return {robot: n(["meshcat","sati","robot"]), objects: n(["meshcat","sati","objects"]),
                cloud: n(["meshcat","sati","cloud"]), hull: n(["meshcat","sati","hull"]), table: n(["meshcat","sati","table"])};
    }""")
    objects = session.objects()
    assert counts["robot"] >= 22, counts  # 2 x (8 links + hand + 2 fingers) + torso and head
    assert counts["objects"] == len(objects) == 7, counts
    assert counts["cloud"] == 1 and counts["hull"] == 1 and counts["table"] == 1, counts
    for o in objects:
        assert page.get_by_test_id(f"label-{o.id}").inner_text() == o.name
    assert page.get_by_test_id("state-badge").inner_text() == "ready"
    assert page.get_by_test_id("control-badge").get_attribute("data-control") == "yes"
    screenshot(page, "01-scene")


def test_toggles_hide_cloud_boxes_and_robot(page) -> None:
    visible = "(p) => window.sati.view.node(p).object.visible"
    toggles = [("toggle-cloud", "cloud"), ("toggle-boxes", "objects"), ("toggle-robot", "robot")]
    for testid, path in toggles:
        page.get_by_test_id(testid).uncheck()
        assert page.evaluate(visible, ["meshcat", "sati", path]) is False
    screenshot(page, "toggles-off")
    for testid, path in toggles:
        page.get_by_test_id(testid).check()
        assert page.evaluate(visible, ["meshcat", "sati", path]) is True


def test_click_opens_a_checked_menu_and_highlights(page, session) -> None:
    obj = by_name(session, "red cube")
    click_object(page, obj.id, button="right")
    menu = page.get_by_test_id("action-menu")
    menu.wait_for(state="visible")
    assert [li.get_attribute("data-action") for li in menu.locator("li[data-action]").all()] == ["pick", "push"]
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("menu-pick").get_attribute("data-disabled") is None
    assert page.get_by_test_id("menu-push").get_attribute("data-disabled") is None
    page.wait_for_selector(f"[data-testid=label-{obj.id}].selected")  # highlighted the frame after
    screenshot(page, "02-menu")
    page.keyboard.press("Escape")
    assert menu.is_hidden()


def test_pick_subaction_place_by_dragging(page, session) -> None:
    obj = by_name(session, "blue box")
    body = body_of(session, obj)
    click_object(page, obj.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    wait_went_through(page, ["ready", "executing", "tooled"])
    assert session.held is not None and session.held.id == obj.id and session.sim.is_held(body)
    assert page.get_by_test_id("held-badge").inner_text() == "holding blue box"
    screenshot(page, "03-subaction-popup")
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    target = (0.56, -0.05)
    drag_marker_to(page, *target)
    pose = page.evaluate("window.sati.markerPose()")
    assert math.dist((pose["x"], pose["y"]), target) < DRAG_TOL_M, pose
    assert float(page.get_by_test_id("target-x").input_value()) == pytest.approx(pose["x"], abs=1e-3)
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]")
    screenshot(page, "04-place-target")
    record_states(page)
    _confirm_and_wait(page, session, "place")
    wait_went_through(page, ["tooled", "executing", "ready"], ACTION_TIMEOUT_MS)
    (x, y, _), q = session.sim.object_pose(body)
    assert math.dist((x, y), (pose["x"], pose["y"])) < PLACE_TOL_M
    # a box looks the same turned by 180 degrees
    assert abs(math.remainder(yaw_of(q) - pose["yaw"], math.pi)) < PLACE_TOL_RAD
    # the engine re-perceives after the action: the page shows the box where it now is
    page.wait_for_function("([id, x, y]) => window.sati.objects().some((o) => o.id === id &&"
                           " Math.hypot(o.position[0] - x, o.position[1] - y) < 0.02)", arg=[obj.id, x, y])
    screenshot(page, "04b-placed")


def test_push_dialog_has_no_ring_and_place_ring_rotates_the_target(page, session) -> None:
    click_object(page, by_name(session, "green cylinder").id)
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    # a push sets no yaw: no ring to drag, no yaw field, no word of turning
    assert page.evaluate("window.sati.marker.ring.visible") is False
    assert page.get_by_test_id("target-yaw").is_hidden()
    assert "ring" not in page.get_by_test_id("target-help").inner_text()
    page.get_by_test_id("cancel-button").click()
    _pick_from_the_menu(page, by_name(session, "red cube"))
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    assert page.evaluate("window.sati.marker.ring.visible") is True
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
    assert [e.action for e in session.history] == ["pick"]  # turning a marker never acts


def test_stack_offers_two_orientation_ghosts(page, session) -> None:
    held, base = by_name(session, "red cube"), by_name(session, "blue box")
    held_body, base_body = body_of(session, held), body_of(session, base)
    _pick_from_the_menu(page, held)
    page.get_by_test_id("subaction-stack").click()
    assert "stack on" in page.get_by_test_id("hint").inner_text()
    click_object(page, base.id)
    page.get_by_test_id("stack-choice").wait_for(state="visible")
    assert page.evaluate("window.sati.view.overlay.children.filter((c) => c.isMesh).length") == 2
    page.get_by_test_id("stack-orientation-1").check()
    screenshot(page, "08-stack-orientations")
    record_states(page)
    _confirm_and_wait(page, session, "stack")
    wait_went_through(page, ["tooled", "executing", "ready"], ACTION_TIMEOUT_MS)
    last = session.history[-1]
    assert last.action == "stack" and last.args == {"on_id": base.id, "orientation": 1}
    (x, y, z), _ = session.sim.object_pose(held_body)
    (bx, by, bz), _ = session.sim.object_pose(base_body)
    assert math.dist((x, y), (bx, by)) < PLACE_TOL_M
    # resting on the blue box: its centre half a cube above the box's top
    assert z == pytest.approx(bz + base.size[2] / 2 + held.size[2] / 2, abs=0.01)


def test_use_as_tool_targets_the_other_object(page, session) -> None:
    tool, target = by_name(session, "orange stick"), by_name(session, "blue box")
    target_body = body_of(session, target)
    _pick_from_the_menu(page, tool)
    page.get_by_test_id("subaction-use_as_tool").click()
    click_object(page, target.id)
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    assert page.get_by_test_id("target-yaw").is_hidden()  # a tool push sets no yaw
    goal = (0.58, -0.15)
    drag_marker_to(page, *goal)
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]")
    start = session.sim.object_pose(target_body)[0]
    record_states(page)
    _confirm_and_wait(page, session, "use_as_tool")
    wait_went_through(page, ["tooled", "executing", "tooled"], ACTION_TIMEOUT_MS)
    last = session.history[-1]
    assert last.action == "use_as_tool" and set(last.args) == {"target_id", "x", "y"}
    assert last.args["target_id"] == target.id and math.dist((last.args["x"], last.args["y"]), goal) < DRAG_TOL_M
    # a tool push is coarse: the box ends within 5 cm of the goal, having moved towards it
    end = session.sim.object_pose(target_body)[0]
    assert math.dist(end[:2], goal) < 0.05 < math.dist(start[:2], goal), (start, end)
    assert page.get_by_test_id("held-badge").inner_text() == "holding orange stick"


def test_plan_preview_plays_a_ghost_arm_before_pick_and_place(page, session) -> None:
    page.get_by_test_id("toggle-preview").check()
    try:
        obj = by_name(session, "red cube")
        click_object(page, obj.id)
        page.get_by_test_id("menu-pick").click()
        page.get_by_test_id("target-dialog").wait_for(state="visible")
        page.wait_for_selector("body[data-preview=playing]", timeout=ACTION_TIMEOUT_MS)
        assert session.state.value == "ready" and session.history == []  # a preview never moves
        screenshot(page, "06-plan-preview")
        _confirm_and_wait(page, session, "pick")
        assert page.get_attribute("body", "data-preview") == "no"
        page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
        assert session.held is not None and session.held.id == obj.id
        page.get_by_test_id("subaction-place").click()
        page.get_by_test_id("target-dialog").wait_for(state="visible")
        page.wait_for_selector("body[data-preview=playing]", timeout=ACTION_TIMEOUT_MS)
        page.get_by_test_id("cancel-button").click()
        assert page.get_attribute("body", "data-preview") == "no"
        assert session.state.value == "tooled"
    finally:
        page.get_by_test_id("toggle-preview").uncheck()
