"""Fixtures of the GUI tests: one Chromium per module; one GUI server per module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from gui.gui_support import (
    engine_session,
    fresh_scene,
    gui_server,
    launch_chromium,
    open_page,
    record_states,
    wait_objects,
)


@pytest.fixture(scope="module")
def browser() -> Iterator:
    """Headless Debian Chromium driven by Playwright (its own browser download is not used)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = launch_chromium(p)
        yield b
        b.close()


@pytest.fixture(scope="module")
def session(request: pytest.FixtureRequest) -> Iterator:
    """The real engine Session of a module: scene ``SCENE`` (default "default"), paced at wall-clock
    speed when the module sets ``REALTIME = True``."""
    scene = getattr(request.module, "SCENE", "default")
    with engine_session(scene, realtime=getattr(request.module, "REALTIME", False)) as s:
        yield s


@pytest.fixture(scope="module")
def server(session) -> Iterator:
    """The GUI server on the module's Session."""
    with gui_server(session) as dut:
        yield dut


@pytest.fixture(scope="module")
def shared_page(browser, server, session) -> Iterator:
    """One page for the module (loading the robot meshes takes seconds in software WebGL)."""
    p = open_page(browser, server.url)
    wait_objects(p, session)
    yield p
    p.context.close()


@pytest.fixture()
def page(shared_page, session) -> Iterator:
    """The shared page on a fresh scene with no menu or dialog open, remembering every state its
    badge shows; a test fails if the page threw."""
    fresh_scene(shared_page, session)
    record_states(shared_page)
    yield shared_page
    assert shared_page.errors == [], f"the page threw: {shared_page.errors}"
