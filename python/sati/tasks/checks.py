"""The geometric feasibility checks the planner asks, answered by the engine and remembered.

Every answer comes from ``Session.feasibility`` (inverse kinematics and collision checks in the
core); answers are cached by the object's perceived pose and the target, so that re-planning
and the suggestions after every action reuse what did not change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from sati.engine.types import State
from sati.tasks.layout import Layout, Placed

#: Targets closer than this (m) share one cached answer.
CACHE_GRID = 0.01
#: Objects whose centre lies within this distance (m) of the one asked about are part of the
#: cache key: a grasp stays feasible while its neighbourhood (where the fingers go) is unchanged.
NEIGHBOURHOOD = 0.12


@dataclass(frozen=True)
class Check:
    """One answer: feasible or not, the arm that would act, and why not in plain words."""

    ok: bool
    arm: str | None = None
    reason: str = ""


def _arm(reason: str) -> str | None:
    for side in ("left", "right"):
        if reason.startswith(side):
            return side
    return None


@dataclass
class Checks:
    """Feasibility of picking an object and of reaching a target on the table, cached.

    Args:
        session: the engine (``sati.engine.Session``); only ``state`` and ``feasibility`` are used.
    """

    session: Any
    calls: int = 0
    _cache: dict[tuple[Any, ...], Check] = field(default_factory=dict)

    def _key(self, *parts: float | str) -> tuple[Any, ...]:
        return tuple(round(p / CACHE_GRID) if isinstance(p, float) else p for p in parts)

    def _ask(self, key: tuple[Any, ...], action: str, **args: Any) -> Check:
        if key not in self._cache:
            self.calls += 1
            ok, reason = self.session.feasibility(action, **args)
            self._cache[key] = Check(ok, _arm(reason) if ok else None, "" if ok else reason)
        return self._cache[key]

    def _neighbours(self, obj: Placed, layout: Layout) -> tuple[Any, ...]:
        near = sorted(o.id for o in layout.objects.values()
                      if o.id != obj.id and math.dist((o.x, o.y), (obj.x, obj.y)) < NEIGHBOURHOOD)
        return tuple(self._key(i, layout[i].x, layout[i].y, layout[i].z) for i in near)

    def pick(self, obj: Placed, layout: Layout) -> Check:
        """Whether ``obj``, where it is perceived now in ``layout``, can be grasped (and by
        which arm)."""
        if self.session.state != State.READY:
            return Check(True, None)  # asked again, for real, when the hands are free
        key = self._key("pick", obj.id, obj.x, obj.y, obj.z) + self._neighbours(obj, layout)
        return self._ask(key, "pick", id=obj.id)

    def reach(self, obj: Placed, x: float, y: float, on_id: str | None = None) -> Check:
        """Whether a hand can carry ``obj`` from where it is perceived to (x, y) on the table
        (onto the object ``on_id`` when given)."""
        if self.session.state == State.READY:
            return self._ask(self._key("reach", obj.id, obj.x, obj.y, x, y), "push", id=obj.id, x=x, y=y)
        held = self.session.held
        if held is None or held.id != obj.id:
            return Check(True, None)
        if on_id is not None:
            return self._ask(self._key("stack", obj.id, on_id), "stack", on_id=on_id, orientation=0)
        return self._ask(self._key("place", obj.id, x, y), "place", x=x, y=y, yaw=0.0)

    def forget(self) -> None:
        """Drops every cached answer (after a reset)."""
        self._cache.clear()
