"""The task panel in the real GUI (headless Chromium, real engine): state a goal, review the
sequence, confirm it, stop it mid-sequence and undo; judged by the simulator's true poses."""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator

import pytest

from gui.gui_support import (
    engine_session,
    gui_server,
    launch_chromium,
    open_page,
    wait_objects,
    wait_state,
)
from sati.tasks.truth import match_bodies
from sati.tasks.view import perceived

#: How far the undone object may end from where it started (m).
TOLERANCE = 0.025


@pytest.fixture(scope="module")
def session() -> Iterator:
    # at wall-clock pace and reduced speed, so that Stop lands while the stack still moves
    # (as fast as it goes, the stack may end before the click arrives)
    with engine_session("default", realtime=True) as s:
        s.motion.speed_scaling = 0.5
        yield s


@pytest.fixture(scope="module")
def page(session) -> Iterator:
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p, gui_server(session) as server:
        browser = launch_chromium(p)
        page = open_page(browser, server.url)
        wait_objects(page, session)
        yield page
        assert page.errors == [], f"the page threw: {page.errors}"
        browser.close()


def _status(page, status: str, timeout_ms: int = 90_000) -> None:
    from playwright.sync_api import TimeoutError as PageTimeout  # the page fixture skips without it

    try:
        page.wait_for_selector(f'[data-testid=task-status][data-status="{status}"]', timeout=timeout_ms)
    except PageTimeout as e:  # told with what the panel shows instead
        shown = page.inner_text("[data-testid=task-status]")
        raise AssertionError(f"the task panel never showed {status!r}; it shows {shown!r}") from e


def test_state_review_confirm_stop_and_undo_a_goal(page, session) -> None:
    layout, _ = perceived(session)
    ids = {o.name: o.id for o in layout.objects.values()}
    red, blue = ids["red cube"], ids["blue box"]
    body = match_bodies(session, layout)[red]
    start = session.sim.object_pose(body)[0]

    page.wait_for_selector("[data-testid=suggestion-0]", timeout=30_000)  # suggestions shown
    page.select_option("[data-testid=goal-kind]", "tower")
    page.check(f"[data-testid=goal-object-{blue}]")  # the base first, then the top
    page.check(f"[data-testid=goal-object-{red}]")
    page.click("[data-testid=goal-state]")
    _status(page, "awaiting_confirmation")
    steps = page.locator("[data-testid^=task-step-]").all_inner_texts()
    assert len(steps) == 2 and "pick red cube" in steps[0] and "stack red cube on blue box" in steps[1], steps
    assert page.evaluate("window.sati.tasks.ghosts.length") == 1, "no ghost of the stacked state"
    assert session.history == [], "something moved before the confirmation"

    # The stack is held still at its first progress report until the runner has taken the Stop
    # (its "stopping" event), so that Stop lands mid-stack however slowly the page answers the
    # click (a software-rendered page under load took longer than the whole stack).
    stacking, stopping = threading.Event(), threading.Event()

    def on_event(e) -> None:
        if e.kind == "task" and str(e.data.get("note", "")).startswith("stopping"):
            stopping.set()
        elif e.kind == "progress" and e.data.get("action") == "stack" and not stacking.is_set():
            stacking.set()
            stopping.wait(180)

    unsubscribe = session.subscribe(on_event)
    try:
        page.click("[data-testid=task-confirm-all]")
        assert stacking.wait(120), "the second step never started"
        page.click("[data-testid=task-stop]")
        assert stopping.wait(180), "the Stop click never reached the task runner"
    finally:
        stopping.set()
        unsubscribe()
    # the Stop ends when the engine has reverted the stack (the arm moves back at half speed),
    # so the repaired plan comes as late as the reverted state (same allowance)
    _status(page, "awaiting_confirmation", timeout_ms=240_000)
    assert "stopped by the operator" in page.inner_text("[data-testid=task-status]")
    wait_state(page, "tooled", timeout_ms=240_000)  # the stopped stack was reverted: the red cube is in the hand again
    assert [e.action for e in session.history] == ["pick"]

    page.click("[data-testid=task-undo]")
    wait_state(page, "ready", timeout_ms=240_000)  # the undo is a whole place; slow on a loaded machine
    page.wait_for_function("() => document.querySelector('[data-testid=task-status]').textContent.includes('undone')",
                           timeout=60_000)  # the repaired plan is shown again
    _status(page, "awaiting_confirmation")
    assert "red cube on blue box" in page.inner_text("[data-testid=task-status]")
    now = session.sim.object_pose(body)[0]
    assert math.dist(now[:2], start[:2]) < TOLERANCE, f"the red cube is {math.dist(now[:2], start[:2]):.3f} m from its start"
    steps = page.locator("[data-testid^=task-step-]").all_inner_texts()
    assert len(steps) == 2 and "pick red cube" in steps[0], "the repaired plan is not shown again"
