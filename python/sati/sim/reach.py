"""Which arm can grasp an object on the table from above: a ring around each arm's base.

This is the criterion the scene generator places objects by. It is deliberately inside what
the core's inverse kinematics reaches: a scan of the table (5 cm grid, fingertips 2 cm above
the top, hand pointing down at yaws 0, 45, 90 and 135°, and 10 cm above that) found the first
unreachable point of the left arm 0.76 m from its base and none nearer, so 0.70 m leaves 6 cm.
``tests/sim/test_random_scenes.py`` checks every generated object with the core's IK.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: x, y of each arm's base (``<side>_panda_link0``) in the world frame (m); see
#: ``python/sati/robots/README.md``.
ARM_BASES: dict[str, tuple[float, float]] = {"left": (0.10, 0.25), "right": (0.10, -0.25)}


@dataclass(frozen=True)
class ReachParams:
    """A top-down grasp at the table height is within reach of an arm when the object's
    centre lies at a horizontal distance ``min_radius`` .. ``max_radius`` (m) from the arm's
    base."""

    min_radius: float = 0.25
    max_radius: float = 0.70
    bases: dict[str, tuple[float, float]] = field(default_factory=lambda: dict(ARM_BASES))


def arms_reaching(x: float, y: float, params: ReachParams = ReachParams()) -> tuple[str, ...]:
    """The arms (``"left"``, ``"right"``) whose reach ring contains the world point (x, y) (m)."""
    return tuple(
        side for side, (bx, by) in params.bases.items()
        if params.min_radius <= math.hypot(x - bx, y - by) <= params.max_radius
    )  # fmt: skip
