"""Keeping track of the objects a goal names when perception loses them and hands out new ids.

When a perception misses the objects, the next one gives them new ids; the goal still names the
old ones. An old object is the new one of the same colour word nearest to where it was last
seen, within ``MATCH_DISTANCE`` and with a similar size.
"""

from __future__ import annotations

import math
from typing import Any

from sati.tasks.goal_spec import goal_from_spec, goal_to_spec
from sati.tasks.goals import Goal
from sati.tasks.layout import Layout

#: Farthest (m, in the plane) a lost object may be from where it was last seen to be re-found.
MATCH_DISTANCE = 0.04
#: Largest difference of any box extent (m) between the lost object and its re-found self.
MATCH_SIZE = 0.02


def reidentify(seen: Layout, now: Layout) -> dict[str, str]:
    """Old id -> new id for the objects of ``seen`` that ``now`` shows under a new id."""
    lost = [o for o in seen.objects.values() if o.id not in now]
    fresh = [o for o in now.objects.values() if o.id not in seen]
    out: dict[str, str] = {}
    for old in lost:
        candidates = [n for n in fresh if n.id not in out.values() and n.colour == old.colour
                      and math.dist((n.x, n.y), (old.x, old.y)) <= MATCH_DISTANCE
                      and all(abs(a - b) <= MATCH_SIZE for a, b in zip(sorted(n.size[:2]), sorted(old.size[:2])))]
        if candidates:
            out[old.id] = min(candidates, key=lambda n: math.dist((n.x, n.y), (old.x, old.y))).id
    return out


def _renamed(value: Any, mapping: dict[str, str]) -> Any:
    if isinstance(value, str):
        return mapping.get(value, value)
    if isinstance(value, list):
        return [_renamed(v, mapping) for v in value]
    if isinstance(value, dict):
        return {k: (v if k == "kind" else _renamed(v, mapping)) for k, v in value.items()}
    return value


def renamed(goal: Goal, mapping: dict[str, str]) -> Goal:
    """The same goal naming the objects by their new ids."""
    if not mapping:
        return goal
    return goal_from_spec(_renamed(goal_to_spec(goal), mapping))
