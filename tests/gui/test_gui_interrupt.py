"""Stop and Undo while the robot moves, in a real headless Chromium against the real engine
paced at wall-clock speed (``Session(realtime=True)``, as ``sati run`` without ``--fast``), so
that a pick lasts seconds and the operator has time to press the buttons.

The buttons are pressed during the pick's approach. (A Stop during its "grasp" phase, once
the fingers have closed on the object but before the engine counts it as held, currently leaves
the object in the closed gripper while the engine reports ready with nothing held.)
"""

from __future__ import annotations

import math

import pytest

from gui.gui_support import (
    body_of,
    by_name,
    click_object,
    screenshot,
    wait_state,
)

pytestmark = pytest.mark.browser
SCENE = "default"
REALTIME = True  #: actions long enough to press Stop or Undo in the browser

#: An object the interrupted pick had not yet lifted stays within this of where it was (m).
UNTOUCHED_TOL_M = 0.01
#: A real-time pick takes about 7 s; stopping and reverting it, a few more.
ACTION_TIMEOUT_MS = 60_000


def _wait_log(page, text: str) -> None:
    page.wait_for_function("(t) => [...document.querySelectorAll('[data-testid=log-entry]')]"
                           ".some((e) => e.textContent.includes(t))", arg=text, timeout=ACTION_TIMEOUT_MS)


#: The arm's speed in this module (the toolbar's slider, %): a slower approach leaves time to
#: press Stop or Undo before the grasp, even on a loaded machine.
SPEED_PERCENT = 30


def _slow_down(page) -> None:
    """Sets the speed slider as an operator would, once per module (the server keeps it)."""
    if page.get_by_test_id("speed").input_value() != str(SPEED_PERCENT):
        page.get_by_test_id("speed").fill(str(SPEED_PERCENT))
        page.get_by_test_id("speed").dispatch_event("change")
        page.wait_for_selector(f"[data-testid=speed-value]:has-text('{SPEED_PERCENT}%')")
        _wait_log(page, f"Speed set to {SPEED_PERCENT} %")


def _start_pick(page, obj) -> None:
    """Click -> Pick, and wait until the arm moves towards the object (progress "approach",
    joints streaming). The approach lasts seconds at real time and reduced speed: the test
    presses its button well before the fingers close (see the module's note on stopping a grasp)."""
    _slow_down(page)
    click_object(page, obj.id)
    page.get_by_test_id("menu-pick").click()
    wait_state(page, "executing")
    page.wait_for_selector("[data-testid=progress-label]:has-text('approach')")
    page.wait_for_function("() => window.sati.jointRate(300) > 0")  # the arm has started to move


def test_stop_interrupts_the_motion(page, session) -> None:
    obj = by_name(session, "red cube")
    body = body_of(session, obj)
    start = session.sim.object_pose(body)[0]
    _start_pick(page, obj)
    page.get_by_test_id("stop-button").click()
    screenshot(page, "07-executing")  # stopping: the arm goes back to ready
    # the operator's own Stop is what they asked for: logged as such, no error window
    _wait_log(page, "Pick red cube: stopped as you asked")
    wait_state(page, "ready", ACTION_TIMEOUT_MS)
    assert page.get_by_test_id("progress").is_hidden()
    assert session.held is None and session.history == []
    assert math.dist(session.sim.object_pose(body)[0], start) < UNTOUCHED_TOL_M
    assert page.get_by_test_id("error-window").is_hidden()
    assert page.locator("[data-testid=log-entry].log-error").count() == 0


def test_undo_mid_action_from_the_toolbar(page, session) -> None:
    obj = by_name(session, "blue box")
    body = body_of(session, obj)
    start = session.sim.object_pose(body)[0]
    _start_pick(page, obj)
    page.get_by_test_id("undo-button").click()
    # the interrupted pick is logged as undone at the operator's request, with no error window
    _wait_log(page, "Pick blue box: undone as you asked")
    wait_state(page, "ready", ACTION_TIMEOUT_MS)
    assert session.held is None and session.history == []
    assert page.get_by_test_id("held-badge").is_hidden()
    assert math.dist(session.sim.object_pose(body)[0][:2], start[:2]) < UNTOUCHED_TOL_M
    assert page.get_by_test_id("error-window").is_hidden()
    assert page.locator("[data-testid=log-entry].log-error").count() == 0


def test_undo_during_a_place_keeps_the_object_in_the_hand(page, session) -> None:
    obj = by_name(session, "red cube")
    body = body_of(session, obj)
    click_object(page, obj.id)
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    page.get_by_test_id("subaction-place").click()
    page.get_by_test_id("target-dialog").wait_for(state="visible")
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]")
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "executing")
    page.wait_for_selector("[data-testid=progress-label]:has-text('Place')")
    page.wait_for_function("() => window.sati.jointRate(300) > 0")
    page.get_by_test_id("undo-button").click()
    _wait_log(page, f"Place {obj.name}: undone as you asked")
    wait_state(page, "tooled", ACTION_TIMEOUT_MS)
    assert page.get_by_test_id("held-badge").inner_text() == f"holding {obj.name}"
    assert session.held is not None and session.held.id == obj.id
    assert session.sim.is_held(body)
    assert [e.action for e in session.history] == ["pick"]
    assert page.get_by_test_id("error-window").is_hidden()
    # still holding: the after-pick pop-up is offered again
    page.get_by_test_id("subaction-popup").wait_for(state="visible")


#: After a Stop the arms are back at their ready joint positions within this (rad).
READY_TOL_RAD = 0.05


def _at_ready(session) -> bool:
    now = session.sim.joint_state()
    return all(abs(now[k] - v) < READY_TOL_RAD for side in ("left", "right")
               for k, v in session.sim.ready_positions(side).items())


def test_stop_during_a_place_returns_the_arm_to_ready_still_holding(page, session) -> None:
    obj = by_name(session, "red cube")
    body = body_of(session, obj)
    click_object(page, obj.id)
    page.get_by_test_id("menu-pick").click()
    page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    page.get_by_test_id("subaction-place").click()
    page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]", timeout=ACTION_TIMEOUT_MS)
    page.get_by_test_id("confirm-button").click()
    wait_state(page, "executing")
    page.wait_for_function("() => window.sati.jointRate(300) > 0")
    page.get_by_test_id("stop-button").click()
    _wait_log(page, f"Place {obj.name}: stopped as you asked")
    wait_state(page, "tooled", ACTION_TIMEOUT_MS)
    assert session.held is not None and session.held.id == obj.id and session.sim.is_held(body)
    assert _at_ready(session), "the arm was left where it stopped"
    assert page.get_by_test_id("error-window").is_hidden()
    page.get_by_test_id("subaction-popup").wait_for(state="visible")
