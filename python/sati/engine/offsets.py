"""Named hand offsets: every hand goal is T_ee = T_obj * T_offset (paper, section III-C).

The tool frame (``left_hand`` / ``right_hand``) sits between the fingertips with z the approach
direction and the fingers closing along its y axis. An object's frame is its perceived box:
z = table normal, x = the major in-plane axis, origin at the box centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sati.engine.poses import Pose


@dataclass(frozen=True)
class HandOffset:
    """A named T_offset: where the tool frame goes relative to an object frame.

    The position is relative to the box centre, in the object frame; ``z_from_top`` (when set)
    replaces z by the box's top surface plus that amount, so one offset serves objects of any
    height. ``roll``, ``pitch``, ``yaw`` (rad) orient the tool frame in the object frame.
    """

    name: str
    doc: str
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    z_from_top: float | None = None
    roll: float = math.pi  # tool z pointing down onto the object
    pitch: float = 0.0
    yaw: float = 0.0

    def pose(self, object_height: float) -> Pose:
        """T_offset for an object of the given box height (m)."""
        z = self.z if self.z_from_top is None else object_height / 2 + self.z_from_top
        return Pose.from_xyz_rpy(self.x, self.y, z, self.roll, self.pitch, self.yaw)


#: The offsets the actions use, by name.
OFFSETS: dict[str, HandOffset] = {
    o.name: o
    for o in (
        HandOffset("pre_grasp", "above the object's top, fingers across its minor (y) axis", z_from_top=0.10),
        HandOffset("grasp", "fingertips 2 cm below the top surface", z_from_top=-0.02),
        HandOffset("lift", "the grasp pose lifted clear of the table", z_from_top=0.15),
    )
}

#: Heights and distances of the motions, in metres.
@dataclass(frozen=True)
class MotionParams:
    """Distances of the approach, retreat and push motions (m) and grasp limits."""

    approach: float = 0.10        #: straight-line descent to a grasp or a release
    lift: float = 0.15            #: straight-line lift after a grasp or a release
    release_clearance: float = 0.006  #: a placed object's bottom above the table when released
    push_height: float = 0.02     #: tool point above the table while pushing
    tool_clearance: float = 0.012  #: a held tool's bottom above the table while it pushes
    tool_standoff: float = 0.05   #: gap between a held tool and the object before a tool push
    push_standoff: float = 0.03   #: gap between the hand and the object before a push
    push_overshoot: float = 0.0   #: extra push distance beyond the target
    max_grasp_width: float = 0.075  #: the Panda opens 8 cm; keep a margin
    min_grasp_depth: float = 0.012  #: fingertips at least this far below the top
    grasp_depth: float = 0.02     #: default fingertip depth below the top
    max_grasp_depth: float = 0.04  #: deepest fingertips below the top (the palm stays clear)
    min_fingertip_height: float = 0.022  #: fingertips at least this far above the table


def grasp_depth(object_height: float, params: MotionParams) -> float:
    """How far below the top surface the fingertips go for an object of this height: the
    default depth, less for low objects so that the fingertips stay clear of the table."""
    depth = min(params.grasp_depth, object_height / 2, object_height - params.min_fingertip_height)
    return max(params.min_grasp_depth, depth)
