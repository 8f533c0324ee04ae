"""Which robot links and which objects a failure or an infeasible verdict names as colliding,
so that the page can draw them in red (as RViz / MoveIt do).

The engine's reply is read in this order: a structured ``collisions`` list of ``{"a", "b"}``
pairs (what the core's ``check_state`` returns) when the error carries one, else the pairs the
message spells as ``"a / b"`` after "would hit:" (the engine's current wording). Only names the
page can draw are kept: links of the robot model, perceived object ids, "table".
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

#: The engine's wording: "... (at the end it would hit: a / b, c / d)".
_HIT = re.compile(r"would hit:\s*([^)]*)")
_QUOTED = re.compile(r"object '([^']+)'")


@dataclass(frozen=True)
class CollisionParts:
    """What to draw in red: robot links (URDF names) and obstacles (object ids or "table")."""

    robot_links: tuple[str, ...] = field(default_factory=tuple)
    obstacles: tuple[str, ...] = field(default_factory=tuple)

    def as_dict(self) -> dict[str, list[str]]:
        """The UI channel's ``collision`` field."""
        return {"robot_links": list(self.robot_links), "obstacles": list(self.obstacles)}


def collision_parts(error: dict[str, Any] | None, reason: str, links: Iterable[str],
                    object_ids: Iterable[str]) -> CollisionParts:
    """The colliding parts a reply names.

    Args:
        error: the failed result's error dict (may carry ``collisions``), or None.
        reason: the plain-words reason (a feasibility verdict or the error's message).
        links: the robot model's link names.
        object_ids: ids of the perceived objects.
    """
    links, ids = set(links), set(object_ids)
    names: list[str] = []
    for pair in (error or {}).get("collisions") or []:
        if isinstance(pair, dict):
            names += [str(pair.get("a", "")), str(pair.get("b", ""))]
    if not names:
        for match in _HIT.finditer(reason or ""):
            for pair in match.group(1).split(","):
                names += [p.strip() for p in pair.split("/")]
    names = [_QUOTED.sub(r"\1", n).removeprefix("object ").strip() for n in names]
    robot = tuple(dict.fromkeys(n for n in names if n in links))
    obstacles = tuple(dict.fromkeys(n for n in names if n in ids or n == "table"))
    return CollisionParts(robot, obstacles)
