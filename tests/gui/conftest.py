"""Fixtures of the GUI tests: one Chromium per module; one GUI server per module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from gui.gui_support import launch_chromium


@pytest.fixture(scope="module")
def browser() -> Iterator:
    """Headless Debian Chromium driven by Playwright (its own browser download is not used)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = launch_chromium(p)
        yield b
        b.close()
