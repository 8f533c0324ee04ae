"""Which arm serves an object: the one on its side of the robot, the other as a fallback."""

from __future__ import annotations

#: Objects within this distance (m) of the robot's mid-plane (y = 0) still prefer the left arm.
MID_PLANE = 0.0


def arms_for(y: float) -> tuple[str, str]:
    """(preferred arm, fallback arm) for a position ``y`` in the robot's base frame (+y = left)."""
    return ("left", "right") if y >= MID_PLANE else ("right", "left")
