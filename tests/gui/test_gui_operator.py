"""What a new operator noticed (issue 12), each in a real headless Chromium against the real
engine (real sati-core, real pybullet, default scene, simulated as fast as it goes): the view
and its panels, the log, Undo, the after-pick pop-up, the dialogs and the progress bar.

One Session, server and page serve the module; ``Session.reset_scene()`` puts the scene back
before every test.
"""

from __future__ import annotations

import itertools
import math

import pytest

from gui.gui_support import (
    body_of,
    by_name,
    click_object,
    drag_marker_to,
    outcome_of,
    screenshot,
    wait_objects,
    wait_state,
)

pytestmark = pytest.mark.browser
SCENE = "default"

ACTION_TIMEOUT_MS = 60_000
#: Labels keep this far (px) from every object's click point.
LABEL_CLEARANCE_PX = 3


def _pick(page, session, name: str):
    """Click -> Pick; waits for the engine's outcome and the pop-up. Returns the object."""
    obj = by_name(session, name)
    click_object(page, obj.id)
    with outcome_of(session, "pick") as outcome:
        page.get_by_test_id("menu-pick").click()
        assert outcome.result(ACTION_TIMEOUT_MS / 1000)["ok"]
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    return obj


def _log(page) -> list[str]:
    return page.locator("[data-testid=log-entry]").all_inner_texts()


def _wait_log(page, text: str) -> None:
    page.wait_for_function("(t) => [...document.querySelectorAll('[data-testid=log-entry]')]"
                           ".some((e) => e.textContent.includes(t))", arg=text, timeout=ACTION_TIMEOUT_MS)


def _rendered_after(page, before: int) -> None:
    page.wait_for_function("(n) => window.sati.renders() > n", arg=before)


def test_labels_never_cover_an_object_and_the_scene_fills_the_view(page, session) -> None:
    page.get_by_test_id("view-operator").click()
    page.wait_for_function("() => document.querySelectorAll('.obj-label').length > 0")
    page.evaluate("() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)))")
    layout = page.evaluate("""() => {
        const labels = [...document.querySelectorAll('.obj-label')].filter((d) => d.style.display !== 'none')
            .map((d) => d.getBoundingClientRect());
        const points = window.sati.objects().map((o) => window.sati.screenPositionOf(o.id));
        return {labels: labels.map((r) => [r.left, r.top, r.right, r.bottom]), points,
                side: document.getElementById('side').getBoundingClientRect().left, height: innerHeight};
    }""")
    assert len(layout["labels"]) == len(session.objects()) == 7
    for x, y in ((p["x"], p["y"]) for p in layout["points"]):
        for left, top, right, bottom in layout["labels"]:
            inside = left - LABEL_CLEARANCE_PX < x < right + LABEL_CLEARANCE_PX and \
                top - LABEL_CLEARANCE_PX < y < bottom + LABEL_CLEARANCE_PX
            assert not inside, f"a label covers the object at ({x:.0f}, {y:.0f})"
    boxes = layout["labels"]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1], ("labels overlap", a, b)
    # every object is in the free area (left of the side panel)
    xs = [p["x"] for p in layout["points"]]
    assert min(xs) >= 0 and max(xs) <= layout["side"]
    span = page.evaluate("""() => {
        const pts = window.sati.framedPoints();
        const s = pts.map((p) => window.sati.worldToScreen(p));
        return {w: Math.max(...s.map((q) => q.x)) - Math.min(...s.map((q) => q.x)),
                h: Math.max(...s.map((q) => q.y)) - Math.min(...s.map((q) => q.y)),
                visible: s.every((q) => q.visible)};
    }""")
    assert span["visible"], span
    # what a preset frames (the table, its objects, the robot's shoulders) fills the free area
    assert span["w"] > 0.75 * layout["side"] or span["h"] > 0.75 * (layout["height"] - 44), span
    screenshot(page, "01b-scene-framed")


def test_show_toggles_redraw_without_moving_the_camera(page) -> None:
    camera = page.evaluate("window.sati.camera()")
    for testid in ("toggle-robot", "toggle-cloud", "toggle-boxes", "toggle-grid"):
        box = page.get_by_test_id(testid)
        before = page.evaluate("window.sati.renders()")
        box.set_checked(not box.is_checked())
        _rendered_after(page, before)
        before = page.evaluate("window.sati.renders()")
        box.set_checked(not box.is_checked())
        _rendered_after(page, before)
    assert page.evaluate("window.sati.camera()")["eye"] == camera["eye"]


def test_table_grid_and_axes_toggle(page) -> None:
    visible = "() => window.sati.view.tableGrid.visible"
    assert page.evaluate(visible) is False
    page.get_by_test_id("toggle-grid").check()
    assert page.evaluate(visible) is True
    # the grid lies on the table top, centred on the table
    z = page.evaluate("() => window.sati.view.tableGrid.position.z - window.sati.marker.tableZ")
    assert 0 <= z < 0.005
    screenshot(page, "09-table-grid")
    page.get_by_test_id("toggle-grid").uncheck()
    assert page.evaluate(visible) is False


def test_camera_presets_and_the_view_is_kept_across_a_reload(page, session) -> None:
    page.get_by_test_id("view-top").click()
    top = page.evaluate("window.sati.camera()")
    assert top["view"] == "top"
    assert top["eye"][2] - top["target"][2] > 5 * math.hypot(top["eye"][0] - top["target"][0],
                                                              top["eye"][1] - top["target"][1])
    page.get_by_test_id("view-robot").click()
    robot = page.evaluate("window.sati.camera()")
    assert robot["eye"][0] < robot["target"][0]  # behind the table, looking out along +x
    page.get_by_test_id("view-top").click()
    page.wait_for_function("() => JSON.parse(localStorage.getItem('sati.camera') || '{}').name === 'top'")
    page.reload()
    page.wait_for_selector("body[data-scene-ready=yes]", timeout=90_000)
    again = page.evaluate("window.sati.camera()")
    assert again["view"] == "top"
    assert math.dist(again["eye"], top["eye"]) < 1e-3 and math.dist(again["target"], top["target"]) < 1e-3
    page.get_by_test_id("view-operator").click()
    page.wait_for_function("() => JSON.parse(localStorage.getItem('sati.camera') || '{}').name === 'operator'")


def test_object_list_selects_by_name_and_says_where_each_is(page, session) -> None:
    objects = session.objects()
    rows = page.locator("[data-testid^=object-row-]")
    assert rows.count() == len(objects)
    for o in objects:
        row = page.get_by_test_id(f"object-row-{o.id}")
        assert o.name in row.inner_text() and row.get_attribute("data-where") == "on the table"
    cube = by_name(session, "red cube")
    page.get_by_test_id(f"object-row-{cube.id}").click()
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("action-menu").get_attribute("data-object-id") == cube.id
    assert page.locator("#action-menu li.header").inner_text() == "red cube"
    page.keyboard.press("Escape")
    _pick(page, session, "red cube")
    page.wait_for_selector(f"[data-testid=object-row-{cube.id}][data-where=held]")
    screenshot(page, "10-object-list")


def test_undo_is_offered_after_a_finished_place_and_puts_the_object_back_in_the_hand(page, session) -> None:
    obj = _pick(page, session, "blue box")
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    drag_marker_to(page, 0.56, -0.05)
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]")
    with outcome_of(session, "place") as outcome:
        page.get_by_test_id("confirm-button").click()
        assert outcome.result(ACTION_TIMEOUT_MS / 1000)["ok"]
    wait_state(page, "ready")
    undo = page.get_by_test_id("undo-button")
    page.wait_for_selector("[data-testid=undo-button]:not([disabled])")
    with outcome_of(session, "undo") as outcome:
        undo.click()
        assert outcome.result(ACTION_TIMEOUT_MS / 1000)["ok"]
    wait_state(page, "tooled")
    assert session.held is not None and session.held.id == obj.id
    # the pop-up comes back: the object is in the hand again
    page.get_by_test_id("subaction-popup").wait_for(state="visible")
    assert "Holding blue box" in page.get_by_test_id("hint").inner_text()
    _wait_log(page, "Undo the place: done in")


def test_log_tells_the_story_of_a_pick(page, session) -> None:
    page.evaluate("document.getElementById('log-panel').innerHTML = ''")
    _pick(page, session, "red cube")
    _wait_log(page, "Pick red cube: done in")
    lines = _log(page)
    assert sum("Pick red cube: started" in ln for ln in lines) == 1, lines
    assert sum("Pick red cube: done in" in ln for ln in lines) == 1, lines
    assert page.locator("[data-testid=log-entry].log-error").count() == 0
    assert page.get_by_test_id("error-window").is_hidden()


def test_a_failure_while_holding_brings_the_pop_up_back_and_is_logged_once(page, session) -> None:
    body = body_of(session, by_name(session, "red cube"))
    _pick(page, session, "red cube")
    page.evaluate("document.getElementById('log-panel').innerHTML = ''")
    # the dialog will not Confirm a target off the table; a raw request is refused by the engine
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-x").fill("1.60")
    page.get_by_test_id("target-x").dispatch_event("change")
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=no]")
    assert page.get_by_test_id("confirm-button").is_disabled()
    assert page.get_by_test_id("target-feasibility").inner_text().startswith("cannot be done: ")
    page.get_by_test_id("cancel-button").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible")
    # refused at the engine's boundary (no motion, so no action_finished): the page's error window says so
    page.evaluate("window.sati.send({type: 'action', action: 'place', args: {x: 1.6, y: 0, yaw: 0}, request_id: 999})")
    page.get_by_test_id("error-window").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    assert "off the table" in page.get_by_test_id("error-message").inner_text()
    assert session.held is not None and session.sim.is_held(body)
    page.get_by_test_id("error-close").click()
    wait_state(page, "tooled")
    page.get_by_test_id("subaction-popup").wait_for(state="visible")
    _wait_log(page, "off the table")
    assert sum("off the table" in ln for ln in _log(page)) == 1, _log(page)  # the failure, once


def test_progress_never_goes_back(page, session) -> None:
    page.evaluate("""() => {
        const p = document.getElementById('progress');
        window.__fractions = [];
        new MutationObserver(() => { if (!p.hidden) window.__fractions.push(Number(p.dataset.fraction)); })
            .observe(p, {attributes: true, attributeFilter: ['data-fraction']});
    }""")
    _pick(page, session, "red cube")
    page.get_by_test_id("subaction-place").click()
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]", timeout=ACTION_TIMEOUT_MS)
    with outcome_of(session, "place") as outcome:
        page.evaluate("window.__fractions.push(-1)")  # a new action may start from 0
        page.get_by_test_id("confirm-button").click()
        assert outcome.result(ACTION_TIMEOUT_MS / 1000)["ok"]
    runs = page.evaluate("window.__fractions")
    place = runs[runs.index(-1) + 1:]
    pick = runs[:runs.index(-1)]
    for run in (pick, place):
        drops = [(a, b) for a, b in itertools.pairwise(run) if b < a - 1e-9 and b != 0]
        assert not drops, run


def test_stack_ghosts_stand_side_by_side_with_a_legend(page, session) -> None:
    _pick(page, session, "red cube")
    base = by_name(session, "blue box")
    page.get_by_test_id("subaction-stack").click()
    click_object(page, base.id)
    page.get_by_test_id("stack-choice").wait_for(state="visible")
    ghosts = page.evaluate("""() => window.sati.view.overlay.children.filter((c) => c.name.startsWith('stack-ghost-'))
        .map((g) => ({p: [g.position.x, g.position.y, g.position.z], color: g.material.color.getHex(),
                      opacity: g.material.opacity}))""")
    assert len(ghosts) == 2
    (a, b) = ghosts
    assert a["p"][2] == pytest.approx(b["p"][2], abs=1e-6)  # same height: not a tower
    assert a["p"][2] > base.position[2] + base.size[2] / 2  # above the object below
    held = session.held
    assert math.dist(a["p"][:2], b["p"][:2]) >= max(held.size[0], held.size[1]), ghosts
    for k, g in enumerate(ghosts):
        swatch = page.get_by_test_id(f"stack-swatch-{k}").evaluate("(e) => getComputedStyle(e).backgroundColor")
        rgb = tuple(int(v) for v in swatch[swatch.index("(") + 1:-1].split(","))
        assert rgb == ((g["color"] >> 16) & 255, (g["color"] >> 8) & 255, g["color"] & 255)
    assert ghosts[0]["opacity"] > ghosts[1]["opacity"]  # A is chosen
    page.get_by_test_id("stack-orientation-1").check()
    opacities = page.evaluate("() => window.sati.view.overlay.children.filter((c) => c.name.startsWith('stack-ghost-'))"
                              ".map((g) => g.material.opacity)")
    assert opacities[1] > opacities[0]
    assert "A: aligned" in page.get_by_test_id("stack-choice").inner_text()
    screenshot(page, "08b-stack-legend")
    page.get_by_test_id("cancel-button").click()


def test_use_as_tool_dialog_says_nothing_of_a_ring(page, session) -> None:
    _pick(page, session, "orange stick")
    page.get_by_test_id("subaction-use_as_tool").click()
    click_object(page, by_name(session, "blue box").id)
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    help_text = page.get_by_test_id("target-help").inner_text()
    assert "ring" not in help_text and "marker" in help_text
    assert page.evaluate("window.sati.marker.ring.visible") is False
    page.get_by_test_id("cancel-button").click()
    page.get_by_test_id("subaction-place").click()
    assert "ring" in page.get_by_test_id("target-help").inner_text()
    assert page.evaluate("window.sati.marker.ring.visible") is True
    page.get_by_test_id("cancel-button").click()


def test_plan_preview_pauses_and_scrubs(page, session) -> None:
    page.get_by_test_id("toggle-preview").check()
    try:
        click_object(page, by_name(session, "red cube").id)
        page.get_by_test_id("menu-pick").click()
        page.wait_for_selector("body[data-preview=playing]", timeout=ACTION_TIMEOUT_MS)
        page.get_by_test_id("preview-play").click()
        assert page.get_attribute("body", "data-preview") == "paused"
        last = int(page.get_by_test_id("preview-scrub").get_attribute("max"))
        assert last > 1
        link = "() => { const p = window.sati.player.p; const k = p.moving[p.moving.length - 1];" \
               " return Array.from(p.ghost.links.get(p.m.links[k]).matrix.elements); }"
        frame = "(i) => { const p = window.sati.player.p; const k = p.moving[p.moving.length - 1]; return p.m.frames[i][k]; }"
        for i in (0, last, last // 2):
            page.get_by_test_id("preview-scrub").fill(str(i))
            assert page.evaluate(link) == pytest.approx(page.evaluate(frame, i), abs=1e-6)
        assert page.get_attribute("body", "data-preview") == "paused"
        page.get_by_test_id("preview-play").click()
        assert page.get_attribute("body", "data-preview") == "playing"
        screenshot(page, "06b-preview-scrub")
        page.get_by_test_id("cancel-button").click()
        assert session.history == []
    finally:
        page.get_by_test_id("toggle-preview").uncheck()


def test_speed_control_sets_the_arm_speed(page, session) -> None:
    page.get_by_test_id("speed").fill("50")
    page.wait_for_function("() => [...document.querySelectorAll('[data-testid=log-entry]')]"
                           ".some((e) => e.textContent.includes('Speed set to 50 %'))")
    assert session.motion.speed_scaling == pytest.approx(0.5)
    page.get_by_test_id("speed").fill("100")
    page.wait_for_function("() => [...document.querySelectorAll('[data-testid=log-entry]')]"
                           ".some((e) => e.textContent.includes('Speed set to 100 %'))")
    assert session.motion.speed_scaling == pytest.approx(1.0)


def test_ping_resolves_after_a_long_time_open(page) -> None:
    # performance.now() passes 1e6 ms after ~16.7 minutes open; a pong still comes back
    rtt = page.evaluate("window.sati.ping(5e6 + performance.now())")
    assert rtt is not None


def test_a_blocked_pick_names_and_draws_red_what_the_hand_would_hit(page, session) -> None:
    cube = by_name(session, "red cube")
    (x, y, _), _ = session.sim.object_pose(body_of(session, cube))
    (_, _, z), q = session.sim.object_pose("cyan_cube")
    session.sim.set_object_pose("cyan_cube", (x, y + 0.065, z), q)  # where a finger goes down
    session.perceive()
    wait_objects(page, session)
    blocker = min(session.objects(), key=lambda o: math.dist(o.position[:2], (x, y + 0.065)))
    cube = by_name(session, "red cube")
    click_object(page, cube.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("menu-pick").get_attribute("data-disabled") == "yes"
    reason = page.get_by_test_id("menu-reason-pick").inner_text()
    assert blocker.name in reason and "obj-" not in reason, reason
    page.wait_for_selector("body[data-collision=shown]")
    red = """(p) => { const c = []; window.sati.view.node(p).object.traverse((m) => {
        if (m.isMesh) c.push(m.material.color.getHex()); }); return c; }"""
    assert set(page.evaluate(red, ["meshcat", "sati", "objects", blocker.id])) == {0xE02020}
    drawn = page.evaluate("window.sati.highlightedPaths()")
    links = [p.rsplit("/", 1)[1] for p in drawn if p.startswith("meshcat/sati/robot/")]
    assert links and all(ln.startswith(("left_panda", "right_panda")) for ln in links), drawn
    for ln in links:
        assert set(page.evaluate(red, ["meshcat", "sati", "robot", ln])) == {0xE02020}, ln
    screenshot(page, "12-blocked-pick-in-red")
    page.keyboard.press("Escape")
    page.wait_for_selector("body[data-collision=no]")
    assert session.history == []


def test_colliding_parts_are_drawn_red_and_restored(page, session) -> None:
    """The drawing half of the red highlight: parts drawn red and their colours restored."""
    obj = by_name(session, "blue box")
    colours = """(paths) => paths.map((p) => { const c = []; window.sati.view.node(p).object.traverse((m) => {
        if (m.isMesh) c.push(m.material.color.getHex()); }); return c; })"""
    paths = [["meshcat", "sati", "robot", "right_panda_hand"], ["meshcat", "sati", "objects", obj.id]]
    before = page.evaluate(colours, paths)
    page.evaluate("(id) => window.sati.view.highlightCollision({robot_links: ['right_panda_hand'], obstacles: [id]})",
                  obj.id)
    assert page.get_attribute("body", "data-collision") == "shown"
    assert all(c == 0xE02020 for part in page.evaluate(colours, paths) for c in part)
    screenshot(page, "11-collision-highlight")
    page.evaluate("window.sati.view.clearCollision()")
    assert page.evaluate(colours, paths) == before
