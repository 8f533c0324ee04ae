"""What the operator sees when an action cannot be done, in a real headless Chromium against the
real engine on the packaged ``far_reach`` scene (a deep table; ``far_box`` at x = 1.12 m is out
of reach of both arms, ``near_box`` is within reach): greyed-out menu items with the reason, and
the error window with an unchanged scene when a target turns out to be out of reach or off the
table."""

from __future__ import annotations

import pytest

from gui.gui_support import (
    assert_unchanged,
    body_of,
    by_name,
    click_object,
    drag_marker_to,
    screenshot,
    truth,
    wait_state,
)

pytestmark = pytest.mark.browser
SCENE = "far_reach"

#: A scene that did not change: every body within this of where it was (m).
UNCHANGED_TOL_M = 0.005
ACTION_TIMEOUT_MS = 60_000


def _far(session):
    """The perceived far_box (perception names it by colour and shape)."""
    return min(session.objects(), key=lambda o: -o.position[0])


def test_menu_greys_out_an_unreachable_pick_with_the_reason(page, session) -> None:
    far, near = _far(session), by_name(session, "red cube")
    assert far.position[0] > 1.0 and body_of(session, far) == "far_box"
    click_object(page, far.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("menu-pick").get_attribute("data-disabled") == "yes"
    assert page.get_by_test_id("menu-reason-pick").inner_text() == f"{far.name} is out of reach of both arms"
    screenshot(page, "02-menu-infeasible")
    page.get_by_test_id("menu-pick").click()  # greyed out: nothing happens
    assert page.get_by_test_id("action-menu").is_visible()
    assert session.state.value == "ready" and session.history == []
    page.keyboard.press("Escape")
    # the reachable one is offered
    click_object(page, near.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]")
    assert page.get_by_test_id("menu-pick").get_attribute("data-disabled") is None
    page.keyboard.press("Escape")


def test_out_of_reach_push_cannot_be_confirmed_and_nothing_moves(page, session) -> None:
    far = _far(session)
    before = truth(session)
    click_object(page, far.id)
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    drag_marker_to(page, 0.90, far.position[1])
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=no]", timeout=ACTION_TIMEOUT_MS)
    assert far.name in page.get_by_test_id("target-feasibility").inner_text()
    assert page.get_by_test_id("confirm-button").is_disabled()
    page.get_by_test_id("cancel-button").click()
    # sent anyway (the page bypassed), the engine refuses it and the window says why
    page.evaluate("([id, y]) => window.sati.send({type: 'action', action: 'push', args: {id, x: 0.9, y, yaw: 0}})",
                  [far.id, far.position[1]])
    page.get_by_test_id("error-window").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    message = page.get_by_test_id("error-message").inner_text()
    assert far.name in message and "out of reach of both arms" in message, message
    screenshot(page, "05-error-window")
    wait_state(page, "ready")
    assert page.locator("[data-testid=log-entry].log-error").count() == 1  # the failure, once
    assert_unchanged(before, truth(session), UNCHANGED_TOL_M)
    page.get_by_test_id("error-close").click()
    assert page.get_by_test_id("error-window").is_hidden()


def test_off_table_target_is_flagged_then_refused_and_nothing_moves(page, session) -> None:
    near = by_name(session, "red cube")
    before = truth(session)
    click_object(page, near.id)
    page.get_by_test_id("menu-push").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    page.get_by_test_id("target-x").fill("1.30")  # the table ends at x = 1.20 m
    page.get_by_test_id("target-x").dispatch_event("change")
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=no]")
    assert "off the table" in page.get_by_test_id("target-feasibility").inner_text()
    assert page.get_by_test_id("confirm-button").is_disabled()
    page.get_by_test_id("cancel-button").click()
    page.evaluate("(id) => window.sati.send({type: 'action', action: 'push', args: {id, x: 1.3, y: 0, yaw: 0}})",
                  near.id)
    page.get_by_test_id("error-window").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    message = page.get_by_test_id("error-message").inner_text()
    assert near.name in message and "off the table" in message, message
    wait_state(page, "ready")
    assert_unchanged(before, truth(session), UNCHANGED_TOL_M)
    page.get_by_test_id("error-close").click()
