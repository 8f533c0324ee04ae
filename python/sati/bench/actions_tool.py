"""The benchmark's choice of a use-as-a-tool request: which object to push with the held stick,
and where, so that an operator would ask for it — the target's way and the stick's sweep are
clear of the other objects for at least one of the places along the stick that the engine
tries (:func:`sati.engine.actions.push.tool_shifts`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sati.engine.actions.push import tool_shifts
from sati.engine.footprint import half_extent_along

#: Push directions tried per object (evenly spaced, in a seeded random order).
DIRECTIONS = 16
#: Margin kept between the stick's sweep and another object's footprint (m).
SWEEP_MARGIN = 0.02
#: How far behind the pushed object the stick starts (the engine's tool standoff plus the
#: stick itself) (m).
TOOL_BEHIND = 0.06
#: Smallest distance from the push target to any other object's centre (m).
TARGET_GAP = 0.09
#: The push target keeps this far inside the table's edge (m).
EDGE_MARGIN = 0.06


def footprint_radius(obj: Any) -> float:
    """Half the diagonal of an object's footprint (m)."""
    return math.hypot(obj.size[0], obj.size[1]) / 2


def sweep_is_clear(stick: Any, obj: Any, others: Sequence[Any], u: np.ndarray, distance: float) -> bool:
    """Whether for some shift along the stick the rectangle it sweeps keeps SWEEP_MARGIN from
    every object of ``others`` (bounded by its footprint's circumradius): from behind ``obj``,
    where the push starts, to behind the target ``distance`` further along ``u``, where the
    undo's push back starts."""
    across = np.array([-u[1], u[0]])
    half_length = max(stick.size[0], stick.size[1]) / 2
    half = half_extent_along(obj, u)
    back, front = half + TOOL_BEHIND + SWEEP_MARGIN, distance + half + TOOL_BEHIND + SWEEP_MARGIN
    centre = np.asarray(obj.position[:2], dtype=float)
    for shift in tool_shifts(stick, obj, u):
        lo, hi = shift - half_length - SWEEP_MARGIN, shift + half_length + SWEEP_MARGIN
        clear = True
        for o in others:
            d = np.asarray(o.position[:2], dtype=float) - centre
            along, side, r = float(d @ u), float(d @ across), footprint_radius(o)
            if -back - r <= along <= front + r and lo - r <= side <= hi + r:
                clear = False
                break
        if clear:
            return True
    return False


def tool_target(stick: Any, candidates: Sequence[Any], everything: Sequence[Any], table: Any,
                rng: np.random.Generator, distance: float,
                feasible: Callable[[Any, float, float], bool]) -> tuple[Any, tuple[float, float]] | None:
    """(object, target) for the first of ``candidates`` that the held ``stick`` can push
    ``distance`` in some direction onto a free spot on the table with a clear sweep and that
    the engine's ``feasible(object, x, y)`` (the operator's menu) accepts; or None."""
    for obj in candidates:
        others = [o for o in everything if o.id not in (obj.id, stick.id)]
        for k in rng.permutation(DIRECTIONS):
            a = 2 * math.pi * float(k) / DIRECTIONS
            u = np.array([math.cos(a), math.sin(a)])
            x, y = obj.position[0] + distance * u[0], obj.position[1] + distance * u[1]
            if table is None or not table.contains(x, y, EDGE_MARGIN):
                continue
            if min((math.dist((x, y), o.position[:2]) for o in others), default=1.0) < TARGET_GAP:
                continue
            if sweep_is_clear(stick, obj, others, u, distance) and feasible(obj, float(x), float(y)):
                return obj, (float(x), float(y))
    return None
