"""Helpers for the browser tests: Chromium launch, page opening, clicks in the 3D view."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "test-artifacts" / "gui"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
]
VIEWPORT = {"width": 1280, "height": 800}
#: Loading the robot meshes into swiftshader WebGL takes a few seconds on 2 cores.
SCENE_TIMEOUT_MS = 90_000


def launch_chromium(playwright):
    """Debian's Chromium, headless with software WebGL; skips when it is not installed."""
    if not CHROMIUM.exists() or shutil.which(str(CHROMIUM)) is None:
        pytest.skip(f"{CHROMIUM} is not installed (Debian package chromium)")
    return playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)


def open_page(browser, url: str):
    """A fresh context and page on ``url``, returned once the scene is drawn."""
    context = browser.new_context(viewport=VIEWPORT)
    page = context.new_page()
    page.errors = []  # type: ignore[attr-defined]
    page.on("pageerror", lambda e: page.errors.append(str(e)))  # type: ignore[attr-defined]
    page.goto(url)
    page.wait_for_selector("body[data-scene-ready=yes]", timeout=SCENE_TIMEOUT_MS)
    return page


def screenshot(page, name: str) -> Path:
    """Saves a screenshot under test-artifacts/gui/ and returns its path."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path))
    return path


def click_object(page, object_id: str, button: str = "left") -> None:
    """Clicks an object's box in the 3D view where window.sati.screenPositionOf says it is."""
    pos = page.evaluate("(id) => window.sati.screenPositionOf(id)", object_id)
    assert pos is not None and pos["visible"], f"{object_id} is not on screen: {pos}"
    page.mouse.click(pos["x"], pos["y"], button=button)


def drag_marker_to(page, x: float, y: float, steps: int = 12) -> None:
    """Drags the target marker's disc to the table point (x, y) (world frame, m)."""
    handles = page.evaluate("window.sati.markerHandles()")
    assert handles is not None, "no target marker is shown"
    z = page.evaluate("window.sati.marker.tableZ")
    to = page.evaluate("(p) => window.sati.worldToScreen(p)", [x, y, z])
    page.mouse.move(handles["disc"]["x"], handles["disc"]["y"])
    page.mouse.down()
    page.mouse.move(to["x"], to["y"], steps=steps)
    page.mouse.up()


def wait_state(page, state: str, timeout_ms: int = 60_000) -> None:
    """Waits until the state badge shows ``state``."""
    page.wait_for_selector(f'[data-testid=state-badge][data-state="{state}"]', timeout=timeout_ms)


def wait_objects(page, session, timeout_ms: int = 30_000) -> None:
    """Waits until the page shows exactly the session's perceived objects where they are."""
    want = {o.id: [round(float(v), 4) for v in o.position] for o in session.objects()}
    page.wait_for_function(
        """(want) => {
            const got = window.sati.objects();
            return got.length === Object.keys(want).length && got.every((o) => want[o.id] &&
                o.position.every((v, i) => Math.abs(v - want[o.id][i]) < 1e-3));
        }""", arg=want, timeout=timeout_ms)


def ws_url(http_url: str) -> str:
    """The websocket URL of a GUI page URL (keeps the token query)."""
    base, _, query = http_url.partition("?")
    return base.replace("http://", "ws://").rstrip("/") + "/ws" + (f"?{query}" if query else "")


def origin_of(http_url: str) -> str:
    """The Origin a page from ``http_url`` sends."""
    return http_url.split("?")[0].rstrip("/")


def hello() -> str:
    """The browser's first message."""
    return json.dumps({"type": "hello", "protocol": 1})
