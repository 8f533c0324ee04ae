"""Values the supervised-autonomy engine hands out: states, perceived objects, results, events.

All poses are in the world frame (z up, the robot's base at the origin, +x towards the table);
lengths in metres, angles in radians, quaternions (x, y, z, w).
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field
from typing import Any

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class State(str, enum.Enum):
    """The engine's state, as in the paper: what the operator may ask for next."""

    READY = "ready"          #: hands empty: pick, push
    EXECUTING = "executing"  #: an action runs: stop / undo only
    TOOLED = "tooled"        #: an object is held: place, stack, use_as_tool, undo


@dataclass(frozen=True)
class PerceivedObject:
    """An object as perception reports it, with an id that is stable across re-perception."""

    id: str            #: stable id, e.g. "obj-3"
    name: str          #: human-readable, e.g. "red box"
    position: Vec3     #: centre of the oriented box, world frame
    orientation: Quat  #: box axes: z = table normal, x = major in-plane axis
    size: Vec3         #: box extents along its axes (the box reaches down to the table)
    color: Vec3        #: mean colour, 0..1 RGB
    point_count: int = 0

    @property
    def yaw(self) -> float:
        """Rotation of the box's x axis about the world z axis, in radians."""
        import math

        x, y, z, w = self.orientation
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


@dataclass(frozen=True)
class ActionError:
    """Why an action failed, for people (message) and programs (code)."""

    code: str     #: e.g. "unreachable", "target_occupied", "grasp_failed", "interrupted", "core_died"
    message: str  #: e.g. "green cylinder is out of reach of both arms"
    #: What collided, when the planner could tell: ``{"a": robot link, "b": obstacle}`` pairs
    #: (an obstacle is an object id, "table" or another robot link).
    collisions: tuple[dict[str, str], ...] = ()


@dataclass(frozen=True)
class ActionResult:
    """The outcome of one action."""

    action: str                      #: "pick", "push", "place", "stack", "use_as_tool", "undo"
    ok: bool
    error: ActionError | None = None
    arm: str | None = None           #: "left" or "right", the arm that acted
    attempts: int = 0                #: planning attempts (1 + disturbance retries)
    timings: dict[str, float] = field(default_factory=dict)  #: perceive_s, plan_s, execute_s, total_s
    args: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Event:
    """One item of the engine's event stream.

    kinds and their data:
      - "state": {"state": "ready"|"executing"|"tooled", "previous": ...}
      - "progress": {"action": str, "fraction": 0..1, "phase": str}
      - "log": {"level": "info"|"warning"|"error", "message": str}
      - "error": {"action": str, "code": str, "message": str}
      - "objects": {"objects": [PerceivedObject as dict, ...]} after every perception
      - "action_started": {"action": str, "args": {...}}
      - "action_finished": {"action": str, "ok": bool, "result": ActionResult as dict}
    """

    kind: str
    data: dict[str, Any]
    time: float = field(default_factory=time.time)
