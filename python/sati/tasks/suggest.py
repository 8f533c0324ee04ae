"""Ranked suggestions of the next action, each concrete, with its arm, a reason in plain words
and a feasibility already checked by planning.

With a goal the first suggestion is the next step of the goal's plan. Without one, in the
ready state the suggestions pick what is in the way of something (an object on another, an
object crowding a neighbour), then what can be picked; while holding something they stack it on
a good base, put it back where it was, or put it at a free spot. Feasibility answers are cached
(sati.tasks.checks), so refreshing after every action costs only what changed.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from typing import Any

from sati.engine.footprint import separation
from sati.engine.types import State
from sati.tasks.checks import Checks
from sati.tasks.goals import Goal
from sati.tasks.layout import Layout, Placed
from sati.tasks.planner import PlannerParams, plan
from sati.tasks.spots import SpotParams, free_spots
from sati.tasks.view import perceived

#: Neighbours closer than this (m, footprint to footprint) crowd each other.
CROWDED = 0.03
#: A base is good when its top is at least this much larger than the held object's footprint.
BASE_AREA_RATIO = 1.0


@dataclass(frozen=True)
class Suggestion:
    """One suggested action.

    Attributes:
        action: the engine action ("pick", "place", "stack", ...).
        args: its arguments for ``Session.start``.
        arm: the arm that would act, when known.
        reason: why, in plain words with object names.
        feasible: checked by planning: True when it can be done now.
        score: higher ranks first.
        object_id: the object it acts on (for the GUI's marker on that object).
    """

    action: str
    args: dict[str, Any]
    arm: str | None
    reason: str
    feasible: bool
    score: float
    object_id: str | None = None
    text: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"action": self.action, "args": dict(self.args), "arm": self.arm, "reason": self.reason,
                "feasible": self.feasible, "score": self.score, "object_id": self.object_id, "text": self.text}


@dataclass
class Suggester:
    """Suggestions for one session, with the feasibility cache kept between refreshes."""

    session: Any
    checks: Checks = field(init=False)
    spots: SpotParams = field(default_factory=SpotParams)

    def __post_init__(self) -> None:
        self.checks = Checks(self.session)

    def suggest(self, goal: Goal | None = None, k: int = 5) -> list[Suggestion]:
        """Up to ``k`` suggestions, best first (see the module docstring).

        Raises:
            ValueError: ``k`` is not a positive integer.
        """
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            raise ValueError(f"k must be a positive integer, got {k!r}")
        if self.session.state == State.EXECUTING:
            return []
        layout, held = perceived(self.session)
        out: list[Suggestion] = []
        if goal is not None:
            out += self._for_goal(layout, held, goal)
        out += self._holding(layout, held) if held is not None else self._ready(layout, k)
        out.sort(key=lambda s: (not s.feasible, -s.score))
        unique: list[Suggestion] = []
        for s in out:
            if all((s.action, s.args) != (u.action, u.args) for u in unique):
                unique.append(s)
        return unique[:k]

    def _for_goal(self, layout: Layout, held: Placed | None, goal: Goal) -> list[Suggestion]:
        p = plan(layout, goal, self.checks, held=held, params=PlannerParams(max_nodes=30))
        if not p.feasible:
            return [Suggestion("none", {}, None, p.reason, False, 10.0, None, "the goal cannot be reached")]
        if p.done:
            return []
        step = p.steps[0]
        start = p.start if held is None else p.start.with_object(held)
        return [Suggestion(step.action, dict(step.args), step.arm, f"for the goal: {step.reason}", True, 10.0,
                           step.object_id, step.describe(start))]

    def _ready(self, layout: Layout, k: int) -> list[Suggestion]:
        """Picks, ranked by why they help; checked by planning in rank order until ``k`` are
        feasible (the rest are not worth a planning call)."""
        ranked = sorted(((*self._why_pick(layout, o), o) for o in layout.objects.values()), key=lambda r: -r[0])
        out: list[Suggestion] = []
        for score, reason, obj in ranked:
            if sum(s.feasible for s in out) >= k:
                break
            check = self.checks.pick(obj, layout)
            arm = f"the {check.arm} arm" if check.arm else "an arm"
            out.append(Suggestion("pick", {"id": obj.id}, check.arm,
                                  reason if check.ok else check.reason, check.ok, score, obj.id,
                                  f"pick {obj.name}" + (f" with {arm}" if check.ok else "")))
        return out

    def _why_pick(self, layout: Layout, obj: Placed) -> tuple[float, str]:
        below = layout.resting_on(obj)
        if below is not None:
            return 3.0, f"{obj.name} is on {below.name}; taking it off frees {below.name}"
        near = [(separation(obj.footprint(), o.footprint()), o) for o in layout.objects.values()
                if o.id != obj.id and layout.on_table(o)]
        gap, other = min(near, key=lambda g: g[0], default=(math.inf, None))
        if other is not None and gap < CROWDED:
            return 2.0 + (CROWDED - gap), f"{obj.name} is close to {other.name}: it blocks the way to {other.name}"
        if max(obj.size[:2]) >= 3 * min(obj.size[:2]):
            return 1.5, f"{obj.name} is long and thin: it can push others as a tool"
        return 1.0 - 0.1 * math.hypot(obj.x, obj.y), f"{obj.name} is free to grasp"

    def _holding(self, layout: Layout, held: Placed) -> list[Suggestion]:
        out = []
        area = held.size[0] * held.size[1]
        for base in layout.objects.values():
            if layout.above(base) or base.size[0] * base.size[1] < BASE_AREA_RATIO * area:
                continue
            ok, why = self.session.feasibility("stack", on_id=base.id, orientation=0)
            flat = base.size[2] <= min(base.size[:2])
            out.append(Suggestion("stack", {"on_id": base.id, "orientation": 0}, None,
                                  f"{base.name} is {'broad and flat' if flat else 'broad'}: a good base for {held.name}"
                                  if ok else why, ok, 2.0 + (0.5 if flat else 0.0), base.id,
                                  f"stack {held.name} on {base.name}"))
        spots = free_spots(layout, held, params=self.spots, near=(held.x, held.y))
        for x, y in spots[:2]:
            back = math.dist((x, y), (held.x, held.y)) < 0.02
            ok, why = self.session.feasibility("place", x=x, y=y, yaw=0.0)
            out.append(Suggestion("place", {"x": round(x, 3), "y": round(y, 3), "yaw": 0.0}, None,
                                  (f"put {held.name} back where it was" if back else
                                   f"a free spot {math.dist((x, y), (held.x, held.y)) * 100:.0f} cm from where "
                                   f"{held.name} was") if ok else why, ok, 1.8 if back else 1.0, held.id,
                                  f"place {held.name} at ({x:.2f}, {y:.2f})"))
        return out


#: One suggester (with its feasibility cache) per live session.
_SUGGESTERS: weakref.WeakKeyDictionary[Any, Suggester] = weakref.WeakKeyDictionary()


def suggest(session: Any, goal: Goal | None = None, k: int = 5) -> list[Suggestion]:
    """Up to ``k`` ranked suggestions for ``session`` (``Session.suggest`` delegates here); the
    feasibility cache lives as long as the session."""
    suggester = _SUGGESTERS.get(session)
    if suggester is None:
        suggester = _SUGGESTERS[session] = Suggester(session)
    return suggester.suggest(goal, k)
