"""place(x, y, yaw) and stack(on, orientation): carry the held object to a pose on the table or
on another object, lower it, release, back to ready."""

from __future__ import annotations

import math

from sati.engine.actions.pick import ensure_holding
from sati.engine.context import ActionContext, aligned
from sati.engine.errors import ActionFailed
from sati.engine.footprint import footprint, object_footprint, separation
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject

PHASES = ["approach", "lower", "release", "retreat"]


def check_place_target(ctx: ActionContext, held: PerceivedObject, x: float, y: float, yaw: float,
                       ignore: tuple[str, ...] = ()) -> None:
    """Raises ActionFailed when (x, y, yaw) is off the table or overlaps a perceived object."""
    table = ctx.world.table
    if table is None:
        raise ActionFailed("no_table", "no table has been perceived")
    target = footprint(x, y, yaw, held.size[0], held.size[1])
    if not all(table.contains(cx, cy, ctx.params.table_margin) for cx, cy in target):
        raise ActionFailed("target_off_table", f"the place target ({x:.2f}, {y:.2f}) puts {held.name} off the table")
    for other in ctx.world.objects():
        if other.id in ignore:
            continue
        if separation(target, object_footprint(other)) < ctx.params.place_margin:
            raise ActionFailed("target_occupied", f"place target overlaps {other.name}")


def place(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose,
          x: float, y: float, yaw: float) -> PerceivedObject:
    """Places the held object with its box centre at (x, y) on the table, rotated to ``yaw``.

    Returns:
        The object as it should now be perceived (for the world model until re-perception).
    """
    check_place_target(ctx, held, x, y, yaw)
    table_z = ctx.world.table.height  # type: ignore[union-attr]
    z = table_z + held.size[2] / 2 + ctx.params.motion.release_clearance
    return _put(ctx, side, held, t_hand_obj, Pose.from_xyz_rpy(x, y, z, 0, 0, yaw), f"to ({x:.2f}, {y:.2f})")


def stack(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose,
          base: PerceivedObject, orientation: int) -> PerceivedObject:
    """Puts the held object on top of ``base``, aligned with it (orientation 0) or turned by 90°
    about the vertical (orientation 1)."""
    if orientation not in (0, 1):
        raise ActionFailed("invalid_argument", f"stack orientation must be 0 or 1, got {orientation}")
    top = base.position[2] + base.size[2] / 2
    z = top + held.size[2] / 2 + ctx.params.motion.release_clearance
    yaw = base.yaw + orientation * math.pi / 2
    goal = Pose.from_xyz_rpy(base.position[0], base.position[1], z, 0, 0, yaw)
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
