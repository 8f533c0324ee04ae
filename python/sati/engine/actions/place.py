"""place(x, y, yaw) and stack(on, orientation): carry the held object to a pose on the table or
on another object, lower it, release, back to ready."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from sati.engine.actions.base import Action, ArgField, Outcome, first_motion
from sati.engine.actions.grasping import (
    check_place_target,
    pick,
    place,
    place_goal,
    stack,
    stack_goal,
)
from sati.engine.context import ActionContext
from sati.engine.errors import ActionFailed
from sati.engine.types import State
from sati.engine.verification import Rests, StacksOn

if TYPE_CHECKING:
    from sati.engine.history import HistoryEntry, Snapshot
    from sati.engine.workspace import Workspace


@dataclass(frozen=True)
class PlaceArgs:
    x: float           #: target centre, world frame (m)
    y: float
    yaw: float = 0.0   #: rotation about the vertical (rad)


class Place(Action):
    """Put the held object down on the table (tooled -> ready)."""

    name = "place"
    label = "Place"
    states = (State.TOOLED,)
    fields = (ArgField("x", "number", doc="target x (m, world)"), ArgField("y", "number", doc="target y (m, world)"),
              ArgField("yaw", "number", required=False, default=0.0, doc="rotation about the vertical (rad)"))
    Args = PlaceArgs

    def check(self, ws: Workspace, args: PlaceArgs) -> None:
        _, held, _ = ws.holding()
        check_place_target(ws, held, args.x, args.y, args.yaw)

    def preview(self, ws: Workspace, ctx: ActionContext, args: PlaceArgs) -> list[Any]:
        side, held, t_hand_obj = ws.holding()
        goal = place_goal(ctx, held, args.x, args.y, args.yaw) * t_hand_obj.inverse()
        return first_motion(ws, (side,), goal.translated(dz=ctx.params.motion.approach), "above the place target")

    def perform(self, ws: Workspace, ctx: ActionContext, args: PlaceArgs, before: Snapshot) -> Outcome:
        side, held, t_hand_obj = ws.holding()
        place(ctx, side, held, t_hand_obj, args.x, args.y, args.yaw)
        others = frozenset(o.id for o in before.objects)
        return Outcome(State.READY, side, held, Rests(held, args.x, args.y, args.yaw, others=others), t_hand_obj)

    def inverse(self, entry: HistoryEntry) -> tuple[str, dict[str, Any]] | None:
        return None if entry.subject_before is None else ("pick", {"id": entry.subject_before.id})

    def revert(self, ws: Workspace, ctx: ActionContext, args: Any, before: Snapshot) -> None:
        _pick_again(ws, ctx, before)


def _pick_again(ws: Workspace, ctx: ActionContext, before: Snapshot) -> None:
    """After an interrupted place or stack: the object left the hand; pick it up again."""
    hand = ws.motion.holding()
    if (hand is not None and ws.gripper_holds(hand[0])) or before.held is None:
        return
    ws.perceive(ctx)
    pick(ctx, ws.object(before.held.id))


@dataclass(frozen=True)
class StackArgs:
    on_id: str            #: the object to stack on
    orientation: int = 0  #: 0 aligned with it, 1 turned by 90°


class Stack(Action):
    """Put the held object on top of another one (tooled -> ready)."""

    name = "stack"
    label = "Stack"
    states = (State.TOOLED,)
    fields = (ArgField("on_id", "id", doc="the object to stack on"),
              ArgField("orientation", "orientation", required=False, default=0,
                       doc="0: aligned with it, 1: turned by 90°"))
    Args = StackArgs
    needs_object = "on_id"
    menu_args: ClassVar[dict[str, Any]] = {"orientation": 0}

    def check(self, ws: Workspace, args: StackArgs) -> None:
        _, held, _ = ws.holding()
        if args.on_id == held.id:
            raise ActionFailed("invalid_target", f"{held.name} cannot be stacked on itself")
        ws.object(args.on_id)

    def preview(self, ws: Workspace, ctx: ActionContext, args: StackArgs) -> list[Any]:
        side, held, t_hand_obj = ws.holding()
        base = ws.object(args.on_id)
        goal = stack_goal(ctx, held, base, args.orientation) * t_hand_obj.inverse()
        return first_motion(ws, (side,), goal.translated(dz=ctx.params.motion.approach), f"above {base.name}")

    def perform(self, ws: Workspace, ctx: ActionContext, args: StackArgs, before: Snapshot) -> Outcome:
        side, held, t_hand_obj = ws.holding()
        base = ws.object(args.on_id)
        stack(ctx, side, held, t_hand_obj, base, args.orientation)
        others = frozenset(o.id for o in before.objects)
        return Outcome(State.READY, side, held, StacksOn(held, base, others=others), t_hand_obj)

    def inverse(self, entry: HistoryEntry) -> tuple[str, dict[str, Any]] | None:
        return None if entry.subject_before is None else ("pick", {"id": entry.subject_before.id})

    def revert(self, ws: Workspace, ctx: ActionContext, args: Any, before: Snapshot) -> None:
        _pick_again(ws, ctx, before)
