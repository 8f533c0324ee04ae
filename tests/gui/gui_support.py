"""Helpers for the browser tests: the real engine and GUI server, Chromium, clicks in the 3D view."""

from __future__ import annotations

import json
import math
import shutil
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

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


#: Each of these must be ignored (logged), never crash or wedge the server.
MALFORMED: list[str | bytes] = [
    "not json", "", "[]", "42", "null", '"hello"', "{}", '{"type": 7}', '{"type": "no_such_type"}',
    '{"type": "menu"}', '{"type": "menu", "object_id": 5}', '{"type": "menu", "object_id": ""}',
    '{"type": "menu", "object_id": "obj-1", "extra": 1}',
    '{"type": "action", "action": "pick", "args": {}}',
    '{"type": "action", "action": "pick", "args": {"id": "obj-1", "evil": "rm -rf"}}',
    '{"type": "action", "action": "fly", "args": {}}',
    '{"type": "action", "action": "place", "args": {"x": NaN, "y": 0, "yaw": 0}}',
    '{"type": "action", "action": "place", "args": {"x": Infinity, "y": 0, "yaw": 0}}',
    '{"type": "action", "action": "place", "args": {"x": 1e400, "y": 0, "yaw": 0}}',
    '{"type": "action", "action": "place", "args": {"x": true, "y": 0, "yaw": 0}}',
    '{"type": "action", "action": "stack", "args": {"on_id": "obj-2", "orientation": 2}}',
    '{"type": "action", "action": "place", "args": [1, 2, 3]}',
    '{"type": "feasibility", "action": "push", "args": {"id": "obj-1", "x": "0.5", "y": 0, "yaw": 0}}',
    '{"type": "hello", "protocol": 1}',
    "[" * 100_000,
    '{"type": "menu", "object_id": "' + "x" * 5000 + '"}',
    b"\x00\x01binary",
    "\ud800".encode("utf-8", "surrogatepass").decode("utf-8", "replace"),
]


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


# ------------------------------------------------------------------ the real engine and server
@contextmanager
def engine_session(scene: str = "default", *, realtime: bool = False) -> Iterator[Any]:
    """The real ``sati.engine.Session`` (real sati-core, real headless pybullet), seed 0.

    ``realtime`` paces the simulation at wall-clock speed (as ``sati run`` without ``--fast``):
    a pick then takes seconds, long enough to press Stop or Undo in the browser.
    Skips the test when no sati-core binary is built.
    """
    from sati.core import find_core_binary

    try:
        find_core_binary()
    except Exception as e:  # noqa: BLE001
        pytest.skip(f"no sati-core binary to run the engine against: {e}")
    from sati.engine import Session

    with Session(scene=scene, headless=True, seed=0, realtime=realtime) as s:
        yield s


@contextmanager
def gui_server(session: Any, **params: Any) -> Iterator[Any]:
    """The real GUI server for ``session`` on a free loopback port."""
    from sati.gui import GuiParams, GuiServer

    dut = GuiServer(session, GuiParams(port=0, **params)).start_in_thread()
    try:
        yield dut
    finally:
        dut.shutdown()


def fresh_scene(page, session) -> None:
    """Puts the scene back (``Session.reset_scene``) and the page to no menu or dialog open,
    whatever the test before left (an action still running, a dialog, a preview, red parts)."""
    if session.state.value == "executing":
        session.stop()  # waits for the stopped action's end
    session.reset_scene()
    wait_state(page, "ready")  # after the reset's state: every earlier result has reached the page
    wait_objects(page, session)
    page.evaluate("window.sati.resetUi()")


def by_name(session, name: str):
    """The perceived object called ``name`` (e.g. "red cube")."""
    return next(o for o in session.objects() if o.name == name)


def truth(session) -> dict[str, tuple]:
    """The simulator's true pose of every body, by scene name (for checking, never for acting)."""
    return {n: session.sim.object_pose(n) for n in session.sim.object_names()}


def body_of(session, obj) -> str:
    """The simulated body nearest (in the table plane) to a perceived object."""
    return min(session.sim.object_names(),
               key=lambda n: math.dist(session.sim.object_pose(n)[0][:2], obj.position[:2]))


def yaw_of(q) -> float:
    """Yaw (rad) of a quaternion (x, y, z, w)."""
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def assert_unchanged(before: dict, after: dict, tol_m: float) -> None:
    """Every body within ``tol_m`` of where it was."""
    for name, (p, _) in before.items():
        assert math.dist(p, after[name][0]) < tol_m, (name, p, after[name][0])


class ActionOutcome:
    """The engine's ``action_finished`` event of the next ``action`` (see :func:`outcome_of`)."""

    def __init__(self, action: str) -> None:
        self.action = action
        self._done = threading.Event()
        self._data: dict = {}

    def on_event(self, event: Any) -> None:
        if event.kind == "action_finished" and event.data.get("action") == self.action and not self._done.is_set():
            self._data = dict(event.data)
            self._done.set()

    def result(self, timeout_s: float = 60.0) -> dict:
        """The finished action's ActionResult as a dict; raises TimeoutError when it does not end."""
        if not self._done.wait(timeout_s):
            raise TimeoutError(f"{self.action} did not finish within {timeout_s} s")
        return self._data["result"]


@contextmanager
def outcome_of(session: Any, action: str) -> Iterator[ActionOutcome]:
    """Listens for the end of the next ``action`` the engine runs (the state badge changes a
    perception before the engine records the outcome, so tests wait for this instead)."""
    outcome = ActionOutcome(action)
    unsubscribe = session.subscribe(outcome.on_event)
    try:
        yield outcome
    finally:
        unsubscribe()


# ------------------------------------------------------------------ what the page went through
def record_states(page) -> None:
    """Makes the page remember every state its badge showed (``window.__states``), so that a
    short ``executing`` (the headless engine acts in about a second) is never missed."""
    page.evaluate("""() => {
        const b = document.querySelector('[data-testid=state-badge]');
        window.__states = [b.dataset.state];
        if (window.__stateObserver) window.__stateObserver.disconnect();
        window.__stateObserver = new MutationObserver(() => {
            const s = b.dataset.state;
            if (window.__states[window.__states.length - 1] !== s) window.__states.push(s);
        });
        window.__stateObserver.observe(b, {attributes: true, attributeFilter: ['data-state']});
    }""")


def wait_went_through(page, states: list[str], timeout_ms: int = 60_000) -> None:
    """Waits until the badge, since :func:`record_states`, showed ``states`` in this order and
    now shows the last of them."""
    page.wait_for_function(
        """(want) => {
            const got = window.__states || [];
            let k = 0;
            for (const s of got) if (k < want.length && s === want[k]) k++;
            return k === want.length && got[got.length - 1] === want[want.length - 1];
        }""", arg=states, timeout=timeout_ms)
