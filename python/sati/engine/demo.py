"""The scripted demo: the whole action repertoire on one scene (``sati demo``)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from sati.engine.session import Session
from sati.engine.types import ActionResult, PerceivedObject


@dataclass(frozen=True)
class Step:
    """One scripted step: a description and the call that performs it."""

    description: str
    run: Callable[[Session], ActionResult | None]


def _find(session: Session, word: str) -> PerceivedObject:
    matches = [o for o in session.objects() if word in o.name]
    if not matches:
        names = ", ".join(o.name for o in session.objects())
        raise LookupError(f"no perceived object named like {word!r} (perceived: {names})")
    return matches[0]


def _free_spot(session: Session, near: tuple[float, float], yaw: float) -> tuple[float, float, float]:
    """The point of a small grid around ``near`` where the held object may be placed (the
    engine's own target checks), farthest from every perceived object."""
    best, best_gap = None, -1.0
    for dx in (-0.06, -0.03, 0.0, 0.03, 0.06):
        for dy in (-0.06, -0.03, 0.0, 0.03, 0.06):
            p = (near[0] + dx, near[1] + dy)
            if not session.feasibility("place", x=p[0], y=p[1], yaw=yaw)[0]:
                continue
            gap = min((math.dist(p, o.position[:2]) for o in session.objects()), default=1.0)
            if gap > best_gap:
                best, best_gap = p, gap
    if best is None:
        raise LookupError(f"no free place target near {near}")
    return best[0], best[1], yaw


def steps() -> Iterator[Step]:
    """perceive, pick, place, stack, push, use as a tool, undo — on the default scene's objects."""
    yield Step("perceive the table", lambda s: (s.perceive(), None)[1])
    yield Step("pick the red box", lambda s: s.pick(_find(s, "red").id))
    yield Step("place it at a free spot", lambda s: s.place(*_free_spot(s, (0.48, 0.36), 0.4)))
    yield Step("pick the cyan cube", lambda s: s.pick(_find(s, "cyan").id))
    yield Step("stack it on the blue box, turned 90°", lambda s: s.stack(_find(s, "blue").id, orientation=1))
    yield Step("push the yellow box 8 cm forward", lambda s: s.push(
        _find(s, "yellow").id, _find(s, "yellow").position[0] + 0.08, _find(s, "yellow").position[1]))
    yield Step("pick the orange stick", lambda s: s.pick(_find(s, "stick").id))
    yield Step("use it to push the purple box 10 cm", lambda s: s.use_as_tool(
        _find(s, "purple").id, _find(s, "purple").position[0] + 0.10, _find(s, "purple").position[1]))
    yield Step("undo: push the purple box back", lambda s: s.undo())
    yield Step("place the stick back at a free spot", lambda s: s.place(*_free_spot(s, (0.76, -0.05), 1.57)))
