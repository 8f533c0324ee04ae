"""Room for a top-down grasp: is there space beside an object for the open fingers and the hand?

The engine grasps an object from above at its centre, the fingers closing across its narrow
horizontal side (squarish objects and cylinders also the other way). A grasp direction is free
when no other object's footprint enters the prism the open fingers sweep on the way down, nor
the prism of the hand body for neighbours tall enough to reach it. Dimensions are the Panda's
(collision meshes ``finger.obj`` and ``hand.obj``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from sati.sim.placement import Placement, footprint, polygons_overlap
from sati.sim.scene import MAX_GRASP_WIDTH, ObjectSpec

#: In-plane sides differing by less than this ratio may be grasped across either side (as
#: the engine's pick does).
SQUARE_RATIO = 1.4


@dataclass(frozen=True)
class GraspClearance:
    """The space a top-down Panda grasp needs (m).

    Attributes:
        open_width: distance between the open fingers.
        finger_depth: thickness of a finger along the closing direction.
        finger_width: width of a finger across the closing direction.
        hand_length: extent of the hand body along the closing direction.
        hand_width: extent of the hand body across it.
        hand_above_fingertips: height of the hand body's bottom above the fingertips.
        grasp_depth: how far below an object's top the fingertips go.
        margin: added on every side of the fingers and the hand.
    """

    open_width: float = 0.08
    finger_depth: float = 0.027
    finger_width: float = 0.021
    hand_length: float = 0.208
    hand_width: float = 0.064
    hand_above_fingertips: float = 0.037
    grasp_depth: float = 0.02
    margin: float = 0.005


def grasp_directions(obj: ObjectSpec, yaw: float) -> list[float]:
    """World yaws (rad) of the closing directions the engine may use for ``obj`` at ``yaw``."""
    sx, sy = obj.size[0], obj.size[1]
    if obj.shape == "cylinder":
        return [yaw + k * math.pi / 4 for k in range(4)]
    minor = yaw if sx <= sy else yaw + math.pi / 2
    directions = [minor]
    if max(sx, sy) <= MAX_GRASP_WIDTH and max(sx, sy) / max(min(sx, sy), 1e-9) < SQUARE_RATIO:
        directions.append(minor + math.pi / 2)
    return directions


def grasp_blockers(
    obj: ObjectSpec,
    where: Placement,
    others: Iterable[tuple[ObjectSpec, Placement]],
    params: GraspClearance = GraspClearance(),
) -> list[str]:
    """Names of the objects in the way of every top-down grasp of ``obj``.

    Args:
        obj: the object to grasp, at ``where`` (world x, y in m; yaw in rad).
        others: every other object with its placement.
        params: the gripper's dimensions.

    Returns:
        Empty when at least one grasp direction is free; otherwise the objects blocking the
        least blocked direction.
    """
    others = list(others)
    best: list[str] | None = None
    for direction in grasp_directions(obj, where.yaw):
        blocking = [o.name for o, p in others if _blocks(obj, where, direction, o, p, params)]
        if best is None or len(blocking) < len(best):
            best = blocking
        if not blocking:
            return []
    return best or []


def _blocks(obj: ObjectSpec, where: Placement, direction: float, other: ObjectSpec,
            at: Placement, g: GraspClearance) -> bool:  # fmt: skip
    outline = footprint(other, at)
    fingers = _rectangle(where, direction, g.open_width / 2 + g.finger_depth + g.margin,
                         g.finger_width / 2 + g.margin)  # fmt: skip
    if polygons_overlap(fingers, outline):
        return True
    hand_bottom = obj.size[2] - g.grasp_depth + g.hand_above_fingertips
    if other.size[2] < hand_bottom - g.margin:
        return False
    hand = _rectangle(where, direction, g.hand_length / 2 + g.margin, g.hand_width / 2 + g.margin)
    return polygons_overlap(hand, outline)


def _rectangle(centre: Placement, direction: float, half_along: float, half_across: float):
    """A rectangle (4, 2) centred on ``centre``, its first half-extent along ``direction``."""
    local = np.array([[half_along, half_across], [-half_along, half_across],
                      [-half_along, -half_across], [half_along, -half_across]])  # fmt: skip
    c, s = math.cos(direction), math.sin(direction)
    return local @ np.array([[c, s], [-s, c]]) + (centre.x, centre.y)
