"""What the actions work with: the robot and camera interfaces, the planner, the world model,
the settings, the event stream and the history. The session owns one and hands it to every
action, so no action reaches into the session itself."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from sati.engine.errors import ActionFailed
from sati.engine.events import EventBus
from sati.engine.interfaces import Robot
from sati.engine.motion import MotionPlanner
from sati.engine.params import EngineParams
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject
from sati.engine.world_model import WorldModel

if TYPE_CHECKING:
    from sati.engine.context import ActionContext
    from sati.engine.history import HistoryEntry

#: The fingers of a hand that holds something stay at least this far apart (m).
HOLDING_MIN_WIDTH = 0.004


@dataclass
class Workspace:
    """The engine's services, shared by the session and the actions.

    Attributes:
        robot: the arm pair and grippers (see :class:`sati.engine.interfaces.Robot`).
        motion: the core's planner, with the planning scene built from ``world``.
        world: the perceived table and objects.
        params: engine settings.
        events: the operator-visible event stream.
        perceive_now: captures the camera, segments and updates ``world`` (set by the session).
        history: every action so far, oldest first.
    """

    robot: Robot
    motion: MotionPlanner
    world: WorldModel
    params: EngineParams
    events: EventBus
    perceive_now: Callable[[], list[PerceivedObject]]
    history: list[HistoryEntry] = field(default_factory=list)

    def perceive(self, ctx: ActionContext | None = None) -> list[PerceivedObject]:
        """Re-perceives the table; the time counts as the action's perceive time."""
        start = time.monotonic()
        try:
            return self.perceive_now()
        finally:
            if ctx is not None:
                ctx.timings.perceive_s += time.monotonic() - start

    def object(self, object_id: str) -> PerceivedObject:
        """A perceived object (on the table or held). Raises ActionFailed("not_found")."""
        try:
            return self.world.get(object_id)
        except KeyError:
            known = ", ".join(f"{o.name} ({o.id})" for o in self.world.objects()) or "none"
            raise ActionFailed("not_found", f"there is no object {object_id!r} on the table; "
                                            f"seen now: {known}") from None

    def holding(self) -> tuple[str, PerceivedObject, Pose]:
        """(hand, held object, T_hand_obj). Raises ActionFailed("not_holding")."""
        hand = self.motion.holding()
        if hand is None:
            raise ActionFailed("not_holding", "the robot holds nothing")
        return hand

    def gripper_holds(self, side: str) -> bool:
        """The gripper's own sensing: the fingers stopped apart, on something."""
        return self.robot.gripper_width(side) > HOLDING_MIN_WIDTH

    def hand_pose(self, side: str) -> Pose:
        """The measured pose of ``side``'s tool frame (world frame)."""
        position, orientation = self.robot.hand_pose(side)
        return Pose(tuple(position), tuple(orientation))

    def last_reversible(self) -> HistoryEntry | None:
        """The newest history entry that undo may reverse, or None."""
        for entry in reversed(self.history):
            if entry.reversible:
                return entry
        return None
