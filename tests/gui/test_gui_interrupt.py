"""Stop and Undo while the robot moves, in a real headless Chromium against the real engine
paced at wall-clock speed (``Session(realtime=True)``, as ``sati run`` without ``--fast``), so
that a pick lasts seconds and the operator has time to press the buttons."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from gui.gui_support import (
    body_of,
    by_name,
    click_object,
    engine_session,
    fresh_scene,
    gui_server,
    open_page,
    screenshot,
    wait_objects,
    wait_state,
)

pytestmark = pytest.mark.browser

#: An object the interrupted pick had not yet lifted stays within this of where it was (m).
UNTOUCHED_TOL_M = 0.01
#: A real-time pick takes about 7 s; stopping and reverting it, a few more.
ACTION_TIMEOUT_MS = 60_000


@pytest.fixture(scope="module")
def session() -> Iterator:
    with engine_session("default", realtime=True) as s:
        yield s


@pytest.fixture(scope="module")
def server(session) -> Iterator:
    with gui_server(session) as dut:
        yield dut


@pytest.fixture(scope="module")
def shared_page(browser, server, session):
    p = open_page(browser, server.url)
    wait_objects(p, session)
    yield p
    p.context.close()


@pytest.fixture()
def page(shared_page, session):
    fresh_scene(shared_page, session)
    yield shared_page
    assert shared_page.errors == [], f"the page threw: {shared_page.errors}"


def _start_pick(page, obj) -> None:
    """Click -> Pick, and wait until the robot is moving (progress shown, joints streaming)."""
    click_object(page, obj.id)
    page.get_by_test_id("menu-pick").click()
    wait_state(page, "executing")
    page.get_by_test_id("progress").wait_for(state="visible")
    page.wait_for_function("() => window.sati.jointRate(500) > 0")  # the arm has started to move


def test_stop_interrupts_the_motion(page, session) -> None:
    obj = by_name(session, "red cube")
    body = body_of(session, obj)
    start = session.sim.object_pose(body)[0]
    _start_pick(page, obj)
    assert page.get_by_test_id("stop-button").is_enabled()
    screenshot(page, "07-executing")
    page.get_by_test_id("stop-button").click()
    page.get_by_test_id("error-window").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    assert "stopped" in page.get_by_test_id("error-message").inner_text()
    wait_state(page, "ready", ACTION_TIMEOUT_MS)
    assert page.get_by_test_id("progress").is_hidden()
    assert session.held is None and session.history == []
    assert math.dist(session.sim.object_pose(body)[0], start) < UNTOUCHED_TOL_M
    page.get_by_test_id("error-close").click()


def test_undo_mid_action_from_the_toolbar(page, session) -> None:
    obj = by_name(session, "blue box")
    body = body_of(session, obj)
    start = session.sim.object_pose(body)[0]
    _start_pick(page, obj)
    assert page.get_by_test_id("undo-button").is_enabled()
    page.get_by_test_id("undo-button").click()
    # the interrupted pick reports that undo stopped and reverted it
    page.get_by_test_id("error-window").wait_for(state="visible", timeout=ACTION_TIMEOUT_MS)
    message = page.get_by_test_id("error-message").inner_text()
    assert "reverted by undo" in message, message
    wait_state(page, "ready", ACTION_TIMEOUT_MS)
    assert session.held is None and session.history == []
    assert page.get_by_test_id("held-badge").is_hidden()
    assert math.dist(session.sim.object_pose(body)[0][:2], start[:2]) < UNTOUCHED_TOL_M
    page.get_by_test_id("error-close").click()
