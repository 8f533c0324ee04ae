"""End-to-end time of the paper's flows clicked through the GUI (first click -> the engine's
outcome), beside the peer measured in the same run: the engine's own time for the same
actions (``ActionResult.timings["total_s"]``). The ratio is what the browser, the operator's
steps (menus, dialogs, feasibility checks) and the websocket add.

Used by :mod:`sati.bench.gui`; the scene is the default one (objects named by perception).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

#: Each flow: its name and the steps it clicks (see :class:`_Driver`).
FLOWS: tuple[str, ...] = ("pick_place", "pick_stack_aligned", "pick_stack_turned", "pick_use_as_tool", "push",
                          "place_then_undo")

ACTION_TIMEOUT_S = 180.0


class _Outcomes:
    """The engine's finished actions, in order (their results as dicts)."""

    def __init__(self, session: Any) -> None:
        self.done: list[dict] = []
        self._cv = threading.Condition()
        self.unsubscribe = session.subscribe(self._on_event)

    def _on_event(self, event: Any) -> None:
        if event.kind == "action_finished":
            with self._cv:
                self.done.append(dict(event.data["result"]))
                self._cv.notify_all()

    def wait(self, count: int) -> list[dict]:
        with self._cv:
            if not self._cv.wait_for(lambda: len(self.done) >= count, ACTION_TIMEOUT_S):
                raise TimeoutError(f"the flow did not finish within {ACTION_TIMEOUT_S} s")
            return self.done[:count]


class _Driver:
    """Clicks through the page like an operator (the same steps as the browser tests)."""

    def __init__(self, page: Any, session: Any) -> None:
        self.page, self.session = page, session

    def obj(self, name: str) -> Any:
        return next(o for o in self.session.objects() if o.name == name)

    def click_object(self, name: str) -> None:
        pos = self.page.evaluate("(id) => window.sati.screenPositionOf(id)", self.obj(name).id)
        self.page.mouse.click(pos["x"], pos["y"])

    def menu(self, name: str, action: str) -> None:
        self.click_object(name)
        self.page.get_by_test_id(f"menu-{action}").click()

    def popup(self, action: str) -> None:
        self.page.get_by_test_id("subaction-popup").wait_for(state="visible", timeout=ACTION_TIMEOUT_S * 1e3)
        self.page.get_by_test_id(f"subaction-{action}").click()

    def drag_marker(self, x: float, y: float) -> None:
        h = self.page.evaluate("window.sati.markerHandles()")
        to = self.page.evaluate("(p) => window.sati.worldToScreen(p)", [x, y, self.page.evaluate("window.sati.marker.tableZ")])
        self.page.mouse.move(h["disc"]["x"], h["disc"]["y"])
        self.page.mouse.down()
        self.page.mouse.move(to["x"], to["y"], steps=8)
        self.page.mouse.up()

    def confirm(self) -> None:
        self.page.wait_for_selector("[data-testid=target-feasibility][data-ok=yes]", timeout=ACTION_TIMEOUT_S * 1e3)
        self.page.get_by_test_id("confirm-button").click()


def _steps(d: _Driver) -> dict[str, tuple[int, Callable[[], None]]]:
    """Per flow: the number of actions it runs, and the clicks after which they all have."""
    def place() -> None:
        d.menu("blue box", "pick")
        d.popup("place")
        d.drag_marker(0.56, -0.05)
        d.confirm()

    def stack(orientation: int) -> Callable[[], None]:
        def run() -> None:
            d.menu("red cube", "pick")
            d.popup("stack")
            d.click_object("blue box")
            d.page.get_by_test_id(f"stack-orientation-{orientation}").check()
            d.confirm()
        return run

    def tool() -> None:
        d.menu("orange stick", "pick")
        d.popup("use_as_tool")
        d.click_object("blue box")
        d.drag_marker(0.58, -0.15)
        d.confirm()

    def push() -> None:
        cyl = d.obj("green cylinder")
        d.menu("green cylinder", "push")
        d.drag_marker(cyl.position[0] - 0.08, cyl.position[1] + 0.02)
        d.confirm()

    def place_undo() -> None:
        place()
        d.page.wait_for_selector("[data-testid=state-badge][data-state=ready]", timeout=ACTION_TIMEOUT_S * 1e3)
        d.page.wait_for_selector("[data-testid=undo-button]:not([disabled])", timeout=ACTION_TIMEOUT_S * 1e3)
        d.page.get_by_test_id("undo-button").click()

    return {"pick_place": (2, place), "pick_stack_aligned": (2, stack(0)), "pick_stack_turned": (2, stack(1)),
            "pick_use_as_tool": (2, tool), "push": (1, push), "place_then_undo": (3, place_undo)}


def measure_flows(page: Any, session: Any) -> dict[str, Any]:
    """Runs every flow once from a fresh scene; returns per flow the end-to-end time (s), the
    engine's time for its actions (s), their ratio and whether every action succeeded."""
    driver = _Driver(page, session)
    out: dict[str, Any] = {}
    for name in FLOWS:
        session.reset_scene()
        page.evaluate("window.sati.resetUi()")
        page.wait_for_selector("[data-testid=state-badge][data-state=ready]", timeout=60_000)
        page.wait_for_function("(n) => window.sati.objects().length === n", arg=len(session.objects()))
        count, clicks = _steps(driver)[name]
        outcomes = _Outcomes(session)
        try:
            started = time.perf_counter()
            clicks()
            results = outcomes.wait(count)
            total = time.perf_counter() - started
        finally:
            outcomes.unsubscribe()
        engine = sum(float((r.get("timings") or {}).get("total_s") or 0.0) for r in results)
        out[name] = {"click_to_done_s": total, "engine_s": engine, "ratio": total / engine if engine else None,
                     "ok": all(r.get("ok") for r in results)}
    return out


def format_flows(flows: dict[str, Any]) -> list[str]:
    """Table rows: flow, end to end, the engine's time, the ratio."""
    lines = [f"{'flow (click -> done)':38} {'GUI s':>8} {'engine s':>9} {'ratio':>6}  ok"]
    for name, f in flows.items():
        ratio = f"{f['ratio']:.2f}" if f["ratio"] else "-"
        lines.append(f"{name:38} {f['click_to_done_s']:8.1f} {f['engine_s']:9.1f} {ratio:>6}  {f['ok']}")
    return lines
