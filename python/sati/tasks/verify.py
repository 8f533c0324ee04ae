"""Checking a step's outcome against what is perceived after it, and noticing scene changes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sati.tasks.layout import Layout, Placed
from sati.tasks.plan import Step


@dataclass(frozen=True)
class VerifyParams:
    """Tolerances of the outcome checks.

    Attributes:
        position: largest distance of a placed object from its planned spot (m, in the plane).
        scene_change: an object that moved more than this between steps, not by the robot,
            means the scene changed (m).
    """

    position: float = 0.03
    scene_change: float = 0.025


def outcome(step: Step, layout: Layout, held: Placed | None, params: VerifyParams, names: Layout) -> str | None:
    """None when the perceived ``layout`` (and the hand) show the step's expected outcome, else
    what is wrong, in plain words (objects named as in ``names``, the plan's start)."""
    name = names.name(step.object_id)
    if step.action == "pick":
        if held is None or held.id != step.object_id:
            return f"{name} is not in the hand after the pick"
        return None
    if held is not None and held.id == step.object_id:
        return f"{name} is still in the hand"
    if step.object_id not in layout:
        return f"{name} is not seen after the {step.action}"
    obj = layout[step.object_id]
    if step.action == "stack":
        below = layout.resting_on(obj)
        if below is None or below.id != step.args["on_id"]:
            return f"{name} is not seen on {names.name(step.args['on_id'])}"
        return None
    assert step.expect is not None
    off = math.dist((obj.x, obj.y), (step.expect.x, step.expect.y))
    if off > params.position or not layout.on_table(obj):
        return f"{name} ended {off * 100:.0f} cm from its target"
    return None


def changes(before: Layout, now: Layout, params: VerifyParams, ignore: tuple[str, ...] = ()) -> list[str]:
    """What moved or disappeared between two perceived layouts, in plain words."""
    out = []
    for obj in before.objects.values():
        if obj.id in ignore:
            continue
        if obj.id not in now:
            out.append(f"{obj.name} is no longer seen")
            continue
        moved = math.dist((obj.x, obj.y), (now[obj.id].x, now[obj.id].y))
        if moved > params.scene_change:
            out.append(f"{obj.name} moved by {moved * 100:.0f} cm")
    return out
