"""The judge's layout: the simulator's true poses, for the bench and the tests only.

The planner never reads this; it judges the engine's claims. Perceived ids are matched once
(at the start of a task) to the simulator's bodies by the nearest true position.
"""

from __future__ import annotations

import math
from typing import Any

from sati.tasks.layout import Layout, Placed


def match_bodies(session: Any, layout: Layout) -> dict[str, str]:
    """Perceived object id -> simulator body name, by the nearest true position in the plane.

    Raises:
        ValueError: two perceived objects match the same body (perception merged or split one).
    """
    names = session.sim.object_names()
    truth = {n: session.sim.object_pose(n)[0] for n in names}
    out: dict[str, str] = {}
    for obj in layout.objects.values():
        body = min(names, key=lambda n: math.dist((obj.x, obj.y), truth[n][:2]))
        if body in out.values():
            raise ValueError(f"{obj.name} and another perceived object are the same simulated body {body}")
        out[obj.id] = body
    return out


def _yaw(q: tuple[float, float, float, float]) -> float:
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def as_perceived(size: tuple[float, float, float], yaw: float) -> tuple[tuple[float, float, float], float]:
    """A box described as perception describes it: the x axis along the longer side of the
    footprint, the yaw in [-pi/2, pi/2). The same box either way; goals that read sizes along
    axes (a line's lengths along its edge) then read the same numbers from the truth as from
    perception, whichever axis the simulated body calls x."""
    sx, sy, sz = size
    if sy > sx:
        sx, sy, yaw = sy, sx, yaw + math.pi / 2
    yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2
    return (sx, sy, sz), yaw


def true_layout(session: Any, bodies: dict[str, str], perceived_start: Layout) -> Layout:
    """The layout of the simulator's true poses, under the perceived ids and names (boxes in
    perception's convention: :func:`as_perceived`)."""
    objects = {}
    for object_id, body in bodies.items():
        position, orientation = session.sim.object_pose(body)
        info = session.sim.object_info(body)
        known = perceived_start[object_id]
        size, yaw = as_perceived(tuple(float(v) for v in info.size), _yaw(tuple(orientation)))  # type: ignore[arg-type]
        objects[object_id] = Placed(object_id, known.name, float(position[0]), float(position[1]), float(position[2]),
                                    yaw, size, known.colour)
    return Layout(objects, perceived_start.table)
