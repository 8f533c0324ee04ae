"""The paper's flows clicked through in a real headless Chromium against the real engine (real
sati-core, real pybullet, default scene, simulated as fast as it goes), each judged by the
simulator's true poses: push; stack aligned; undo after pick, push, stack and a tool push.
(Pick -> place, stack turned 90° and pick -> use as a tool are in test_gui_page.py; undo after a
place in test_gui_operator.py; undo during a motion and stop in test_gui_interrupt.py; two tabs
with a hand-off in test_gui_protocol.py.)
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
    wait_state,
    yaw_of,
)

pytestmark = pytest.mark.browser
SCENE = "default"

ACTION_TIMEOUT_MS = 60_000
#: Issue 5's tolerances: a push ends within 3 cm, a placed or stacked object within 2 cm.
PUSH_TOL_M = 0.03
PLACE_TOL_M = 0.02
#: An undo puts an object back within this of where it was (it pushes it back: a push's tolerance).
UNDO_TOL_M = 0.03
#: A tool push is coarser (test_gui_page.py: within 5 cm), and so is pushing back with the tool.
TOOL_UNDO_TOL_M = 0.05


def _run(page, session, action: str, click) -> dict:
    """Does ``click`` (which starts ``action`` in the page) and returns the engine's result."""
    with outcome_of(session, action) as outcome:
        click()
        result = outcome.result(ACTION_TIMEOUT_MS / 1000)
    assert result["ok"], result["error"]
    return result


def _pick(page, session, name: str):
    obj = by_name(session, name)
    click_object(page, obj.id)
    _run(page, session, "pick", lambda: page.get_by_test_id("menu-pick").click())
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    return obj


def _confirm(page, session, action: str) -> dict:
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]", timeout=ACTION_TIMEOUT_MS)
    return _run(page, session, action, lambda: page.get_by_test_id("confirm-button").click())


def _undo(page, session) -> None:
    page.wait_for_selector("[data-testid=undo-button]:not([disabled])")
    _run(page, session, "undo", lambda: page.get_by_test_id("undo-button").click())


def _push(page, session, name: str, goal: tuple[float, float]) -> str:
    obj = by_name(session, name)
    click_object(page, obj.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    drag_marker_to(page, *goal)
    _confirm(page, session, "push")
    wait_state(page, "ready")
    return body_of(session, obj)


def test_push_moves_the_object_to_the_marker_and_undo_brings_it_back(page, session) -> None:
    obj = by_name(session, "green cylinder")
    body = body_of(session, obj)
    start = session.sim.object_pose(body)[0]
    goal = (obj.position[0] - 0.08, obj.position[1] + 0.02)
    served = session.plans.served
    _push(page, session, "green cylinder", goal)
    # the dialog's verdict was planned as the push plans: Confirm ran that very plan
    assert session.plans.served == served + 1 and session.plans.served_plan is not None
    end = session.sim.object_pose(body)[0]
    assert math.dist(end[:2], goal) < PUSH_TOL_M, (end, goal)
    _undo(page, session)
    wait_state(page, "ready")
    back = session.sim.object_pose(body)[0]
    assert math.dist(back[:2], start[:2]) < UNDO_TOL_M, (back, start)


def test_stack_aligned_and_undo_puts_it_back_in_the_hand(page, session) -> None:
    held, base = by_name(session, "red cube"), by_name(session, "blue box")
    held_body, base_body = body_of(session, held), body_of(session, base)  # before it is lifted
    _pick(page, session, "red cube")
    page.get_by_test_id("subaction-stack").click()
    click_object(page, base.id)
    page.get_by_test_id("stack-choice").wait_for(state="visible")
    assert page.get_by_test_id("stack-orientation-0").is_checked()
    _confirm(page, session, "stack")
    wait_state(page, "ready")
    assert session.history[-1].args == {"on_id": base.id, "orientation": 0}
    (x, y, z), q = session.sim.object_pose(held_body)
    (bx, by, bz), bq = session.sim.object_pose(base_body)
    assert math.dist((x, y), (bx, by)) < PLACE_TOL_M
    assert z == pytest.approx(bz + base.size[2] / 2 + held.size[2] / 2, abs=0.01)
    # aligned: the cube's yaw matches the box's (a cube looks the same every quarter turn)
    assert abs(math.remainder(yaw_of(q) - yaw_of(bq), math.pi / 2)) < math.radians(10)
    _undo(page, session)
    wait_state(page, "tooled")
    assert session.held is not None and session.held.id == held.id and session.sim.is_held(held_body)
    page.get_by_test_id("subaction-popup").wait_for(state="visible")


def test_undo_after_a_pick_puts_the_object_back(page, session) -> None:
    obj = by_name(session, "blue box")
    body = body_of(session, obj)
    start = session.sim.object_pose(body)[0]
    _pick(page, session, "blue box")
    _undo(page, session)
    wait_state(page, "ready")
    assert session.held is None and not session.sim.is_held(body)
    assert math.dist(session.sim.object_pose(body)[0], start) < UNDO_TOL_M
    # the object is perceived again where it was
    page.wait_for_function("([x, y]) => window.sati.objects().some((o) => Math.hypot(o.position[0] - x,"
                           " o.position[1] - y) < 0.03)", arg=[start[0], start[1]])


def test_undo_after_a_tool_push_brings_the_target_back_and_keeps_the_tool(page, session) -> None:
    tool = _pick(page, session, "orange stick")
    target = by_name(session, "blue box")
    body = body_of(session, target)
    start = session.sim.object_pose(body)[0]
    page.get_by_test_id("subaction-use_as_tool").click()
    click_object(page, target.id)
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    drag_marker_to(page, 0.58, -0.15)
    _confirm(page, session, "use_as_tool")
    wait_state(page, "tooled")
    moved = session.sim.object_pose(body)[0]
    assert math.dist(moved[:2], start[:2]) > TOOL_UNDO_TOL_M  # it did move
    _undo(page, session)
    wait_state(page, "tooled")
    assert session.held is not None and session.held.id == tool.id
    assert math.dist(session.sim.object_pose(body)[0][:2], start[:2]) < TOOL_UNDO_TOL_M
