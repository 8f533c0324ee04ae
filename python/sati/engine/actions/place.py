"""place(x, y, yaw) and stack(on, orientation): carry the held object to a pose on the table or
on another object, lower it, release, back to ready."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from sati.engine.actions.base import Action, ArgField, Outcome, show_xy
from sati.engine.actions.pick import ensure_holding, first_motion
from sati.engine.context import ActionContext, aligned
from sati.engine.errors import ActionFailed
from sati.engine.footprint import footprint, object_footprint, separation
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject, State
from sati.engine.verification import Rests, StacksOn

if TYPE_CHECKING:
    from sati.engine.history import HistoryEntry, Snapshot
    from sati.engine.workspace import Workspace

PHASES = ["approach", "lower", "release", "retreat"]


def check_place_target(ctx: ActionContext | Workspace, held: PerceivedObject, x: float, y: float, yaw: float,
                       ignore: tuple[str, ...] = ()) -> None:
    """Raises ActionFailed when (x, y, yaw) is off the table or overlaps a perceived object."""
    table = ctx.world.table
    if table is None:
        raise ActionFailed("no_table", "no table has been perceived")
    target = footprint(x, y, yaw, held.size[0], held.size[1])
    if not all(table.contains(cx, cy, ctx.params.table_margin) for cx, cy in target):
        raise ActionFailed("target_off_table", f"the place target {show_xy(x, y)} puts {held.name} off the table")
    for other in ctx.world.objects():
        if other.id in ignore:
            continue
        if separation(target, object_footprint(other)) < ctx.params.place_margin:
            raise ActionFailed("target_occupied", f"place target overlaps {other.name}")


def _stack_goal(ctx: ActionContext, held: PerceivedObject, base: PerceivedObject, orientation: int) -> Pose:
    """The held object's pose on top of ``base``, aligned (0) or turned 90° (1)."""
    top = base.position[2] + base.size[2] / 2
    z = top + held.size[2] / 2 + ctx.params.motion.release_clearance
    yaw = base.yaw + orientation * math.pi / 2
    return Pose.from_xyz_rpy(base.position[0], base.position[1], z, 0, 0, yaw)


def _place_goal(ctx: ActionContext, held: PerceivedObject, x: float, y: float, yaw: float) -> Pose:
    table_z = ctx.world.table.height  # type: ignore[union-attr]
    z = table_z + held.size[2] / 2 + ctx.params.motion.release_clearance
    return Pose.from_xyz_rpy(x, y, z, 0, 0, yaw)


def place(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose,
          x: float, y: float, yaw: float) -> PerceivedObject:
    """Places the held object with its box centre at (x, y) on the table, rotated to ``yaw``.

    Returns:
        The object as it should now be perceived (for the world model until re-perception).
    """
    check_place_target(ctx, held, x, y, yaw)
    return _put(ctx, side, held, t_hand_obj, _place_goal(ctx, held, x, y, yaw), f"to {show_xy(x, y)}")


def stack(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose,
          base: PerceivedObject, orientation: int) -> PerceivedObject:
    """Puts the held object on top of ``base``, aligned with it (orientation 0) or turned by 90°
    about the vertical (orientation 1)."""
    goal = _stack_goal(ctx, held, base, orientation)
    placed = _put(ctx, side, held, t_hand_obj, goal, f"onto {base.name}", ignore=(base.id,))
    ctx.world.stack_on(held.id, base.id)
    return placed


def _put(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose, object_goal: Pose,
         where: str, ignore: tuple[str, ...] = ()) -> PerceivedObject:
    ctx.plan_phases(PHASES)
    hand_goal = object_goal * t_hand_obj.inverse()  # T_ee = T_obj * T_offset, T_offset = T_hand_obj^-1
    above = hand_goal.translated(dz=ctx.params.motion.approach)
    ctx.begin("approach")
    ctx.motion.sync_scene(ctx.world, ignore=ignore)
    ctx.move_to(side, above, what=f"with {held.name} above its target {where}")
    ensure_holding(ctx, side, held)
    hand_goal = aligned(hand_goal, ctx.hand_pose(side))  # the approach may have turned the hand by pi
    ctx.begin("lower")
    ctx.motion.sync_scene(ctx.world, ignore=ignore + tuple(o.id for o in ctx.world.objects()))
    ctx.move_line(side, [hand_goal], what=f"down {where}", collisions=False)
    ctx.begin("release")
    ctx.open_gripper(side)
    ctx.motion.detach(side)
    placed = PerceivedObject(
        id=held.id, name=held.name, position=object_goal.position, orientation=object_goal.orientation,
        size=held.size, color=held.color, point_count=held.point_count,
    )
    ctx.world.put_down(placed)
    ctx.begin("retreat")
    ctx.motion.sync_scene(ctx.world)
    ctx.retreat(side, [hand_goal.translated(dz=ctx.params.motion.lift)], what="up from the release")
    return placed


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
        goal = _place_goal(ctx, held, args.x, args.y, args.yaw) * t_hand_obj.inverse()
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
    from sati.engine.actions.pick import pick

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
        goal = _stack_goal(ctx, held, base, args.orientation) * t_hand_obj.inverse()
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
