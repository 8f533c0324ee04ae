"""GUI latency in headless Chromium: click -> menu, confirm -> robot moves, joint-state rate, and
the end-to-end time of each paper flow (click -> done; :mod:`sati.bench.gui_flows`).

Runs the real engine (real core, pybullet in real time), the GUI server and Debian's Chromium
(software WebGL). Peers measured in the same run: the websocket round trip (ping -> pong, the
floor of anything the server answers) and showing a plain DOM element (the floor of any menu).
"""

from __future__ import annotations

import argparse
import statistics
from typing import Any

from sati.bench.gui_flows import format_flows, measure_flows
from sati.bench.stats import summarize

#: The issue's targets.
CLICK_TO_MENU_TARGET_MS = 100.0
CONFIRM_TO_MOTION_TARGET_MS = 300.0
JOINT_RATE_TARGET_HZ = 20.0

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--trials", type=int, default=5, help="clicks and pick/undo cycles (default 5)")
    parser.add_argument("--scene", default="default", help="scene (default: default)")
    parser.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    parser.add_argument("--core", default=None, metavar="ENDPOINT", help="a running core (default: private)")
    parser.add_argument("--no-flows", action="store_true", help="skip the end-to-end time of the paper's flows")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Measures the GUI's latencies; returns figures in ms and Hz."""
    from playwright.sync_api import sync_playwright

    from sati.engine import Session
    from sati.gui import GuiParams, GuiServer

    trials = max(1, int(getattr(args, "trials", 5)))
    with Session(scene=getattr(args, "scene", "default"), headless=True, seed=getattr(args, "seed", 0),
                 realtime=True, core=getattr(args, "core", None)) as session:
        server = GuiServer(session, GuiParams(port=0)).start_in_thread()
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                try:
                    page = browser.new_page(viewport={"width": 1280, "height": 800})
                    page.goto(server.url)
                    page.wait_for_selector("body[data-scene-ready=yes]", timeout=120_000)
                    result = _measure(page, session, trials)
                    if not getattr(args, "no_flows", False):
                        result["flows"] = measure_flows(page, session)
                    return result
                finally:
                    browser.close()
        finally:
            server.shutdown()


def _measure(page, session, trials: int) -> dict[str, Any]:
    target = _pickable(session)
    menu, checked, motion, rates = [], [], [], []
    # warm-up: the first frames after loading compile shaders (hundreds of ms in software GL)
    _click(page, target.id)
    page.wait_for_selector("[data-testid=action-menu][data-checked=yes]", timeout=60_000)
    page.keyboard.press("Escape")
    idle = page.evaluate("new Promise((r) => setTimeout(() => r(window.sati.jointRate(1000)), 1000))")
    for _ in range(trials):
        page.evaluate(_SETTLE)
        _click(page, target.id)
        page.wait_for_function("() => { const s = window.sati.stats(); return s.menuPaintedAt !== null && "
                               "s.menuCheckedAt !== null; }", timeout=60_000)
        s = page.evaluate("window.sati.stats()")
        menu.append((s["menuPaintedAt"] - s["clickAt"]) / 1e3)
        checked.append((s["menuCheckedAt"] - s["clickAt"]) / 1e3)
        page.get_by_test_id("menu-pick").click()
        page.wait_for_function("() => window.sati.stats().motionAt !== null", timeout=60_000)
        page.wait_for_selector('[data-testid=state-badge][data-state="tooled"]', timeout=180_000)
        s = page.evaluate("window.sati.stats()")
        motion.append((s["motionAt"] - s["confirmAt"]) / 1e3)
        rates.append(_rate(s["transformTimes"], s["motionAt"]))
        page.get_by_test_id("subaction-popup").wait_for(state="visible")
        page.get_by_test_id("subaction-undo").click()
        page.wait_for_selector('[data-testid=state-badge][data-state="ready"]', timeout=180_000)
        page.wait_for_function(f"() => window.sati.objects().some((o) => o.id === '{target.id}')")
    pings = [page.evaluate("window.sati.ping()") / 1e3 for _ in range(20)]
    dom = []
    for _ in range(20):
        page.evaluate(_SETTLE)
        dom.append(page.evaluate(_DOM_PEER) / 1e3)
    return {
        "object": target.name,
        "click_to_menu": summarize(menu),
        "click_to_checked_menu": summarize(checked),
        "confirm_to_motion": summarize(motion),
        "joint_rate_hz": {"median": statistics.median(rates), "min": min(rates), "idle": idle},
        "peers": {"websocket_round_trip": summarize(pings), "dom_show": summarize(dom)},
        "targets": {"click_to_menu_ms": CLICK_TO_MENU_TARGET_MS,
                    "confirm_to_motion_ms": CONFIRM_TO_MOTION_TARGET_MS,
                    "joint_rate_hz": JOINT_RATE_TARGET_HZ},
    }


# Wait until the page draws frames quickly again (software WebGL renders a changed scene in
# hundreds of ms): the operator clicks a settled view. Gives up after 10 s.
_SETTLE = """() => new Promise((resolve) => {
    let last = performance.now(), calm = 0; const t0 = last;
    const tick = (now) => {
        calm = now - last < 40 ? calm + 1 : 0; last = now;
        if (calm >= 5 || now - t0 > 10000) resolve(now - t0); else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
})"""


# Show a hidden element and wait for the frame that paints it (same measure as the menu's).
_DOM_PEER = """() => new Promise((resolve) => {
    const el = document.createElement('div'); el.hidden = true; el.textContent = 'peer';
    document.body.appendChild(el);
    const t0 = performance.now(); el.hidden = false;
    requestAnimationFrame(() => { const dt = performance.now() - t0; el.remove(); resolve(dt); });
})"""


def _pickable(session):
    for o in session.objects():
        ok, _ = session.feasibility("pick", id=o.id)
        if ok:
            return o
    raise RuntimeError("no object of the scene can be picked; cannot measure")


def _click(page, object_id: str) -> None:
    pos = page.evaluate("(id) => window.sati.screenPositionOf(id)", object_id)
    page.mouse.click(pos["x"], pos["y"])


def _rate(times_ms: list[float], start_ms: float, window_s: float = 2.0) -> float:
    """Updates per second over the first ``window_s`` of motion."""
    inside = [t for t in times_ms if start_ms <= t <= start_ms + window_s * 1e3]
    if len(inside) < 2:
        return 0.0
    return (len(inside) - 1) / ((inside[-1] - inside[0]) / 1e3)


def format(result: dict[str, Any]) -> str:
    """A table of the figures beside their targets and peers."""
    rows = [
        ("click -> menu shown", result["click_to_menu"], f"<= {CLICK_TO_MENU_TARGET_MS:.0f} ms"),
        ("click -> menu checked (feasibility)", result["click_to_checked_menu"], ""),
        ("confirm -> robot starts moving", result["confirm_to_motion"], f"<= {CONFIRM_TO_MOTION_TARGET_MS:.0f} ms"),
        ("peer: websocket round trip", result["peers"]["websocket_round_trip"], ""),
        ("peer: show a DOM element", result["peers"]["dom_show"], ""),
    ]
    lines = [f"GUI latency in headless Chromium (object: {result['object']})",
             f"{'':38} {'median':>8} {'p95':>8} {'max':>8}  target"]
    for name, s, target in rows:
        lines.append(f"{name:38} {s['median_ms']:7.1f}  {s['p95_ms']:7.1f}  {s['max_ms']:7.1f}   {target}")
    jr = result["joint_rate_hz"]
    lines.append(f"{'joint-state updates during motion':38} {jr['median']:6.1f} Hz (min {jr['min']:.1f}, "
                 f"idle {jr['idle']:.1f})  >= {JOINT_RATE_TARGET_HZ:.0f} Hz")
    if "flows" in result:
        lines += ["", *format_flows(result["flows"])]
    return "\n".join(lines)
