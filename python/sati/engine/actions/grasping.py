"""The arm motions behind pick, place and stack: grasp an object and lift it, carry the held
object to a pose and put it down. The actions (pick.py, place.py) and their reverts (a pick is
undone by a place, an interrupted place by a pick) call them."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from sati.engine.actions.base import show_xy
from sati.engine.arms import arms_for
from sati.engine.context import ActionContext, aligned, end_state
from sati.engine.errors import ActionFailed
from sati.engine.footprint import footprint, object_footprint, separation
from sati.engine.held_tilt import measure_tilt
from sati.engine.naming import is_round
from sati.engine.offsets import OFFSETS, grasp_depth
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject
from sati.engine.workspace import HOLDING_MIN_WIDTH

if TYPE_CHECKING:
    from sati.engine.workspace import Workspace

PICK_PHASES = ["approach", "descend", "grasp", "lift", "return"]
PUT_PHASES = ["approach", "lower", "release", "retreat"]

#: Objects whose in-plane sides differ by less than this ratio may also be grasped across x.
SQUARE_RATIO = 1.4


def grasp_pose(obj: PerceivedObject, ctx: ActionContext, turn: float = 0.0) -> Pose:
    """T_ee = T_obj * T_offset("grasp"), with the fingertip depth suited to the object's height;
    ``turn`` rotates the grasp about the vertical (pi/2: fingers across the object's x axis).

    A round object is held at its centre of mass (the fingers across its axis, at half its
    height, as low as the fingertips may go): held above it, a cylinder swivels about the
    line between the two contacts and ends on its side when it is put down."""
    depth = grasp_depth(obj.size[2], ctx.params.motion)
    if is_round(obj.name):
        m = ctx.params.motion
        depth = max(depth, min(obj.size[2] / 2, obj.size[2] - m.min_fingertip_height, m.max_grasp_depth))
    offset = OFFSETS["grasp"]
    t_offset = Pose.from_xyz_rpy(offset.x, offset.y, obj.size[2] / 2 - depth, offset.roll, offset.pitch,
                                 offset.yaw - turn)
    return Pose(obj.position, obj.orientation) * t_offset


def grasp_turns(obj: PerceivedObject, ctx: ActionContext) -> list[float]:
    """The grasp rotations to try: across the minor axis, and across the major one for squarish
    objects that fit the gripper that way too."""
    turns = [0.0]
    sx, sy = obj.size[0], obj.size[1]
    if sx <= ctx.params.motion.max_grasp_width and max(sx, sy) / max(min(sx, sy), 1e-6) < SQUARE_RATIO:
        turns.append(math.pi / 2)
    return turns


def check_graspable(obj: PerceivedObject, ctx: ActionContext) -> None:
    """Raises ActionFailed when the object is wider than the open gripper across its minor axis."""
    width = min(obj.size[0], obj.size[1])
    if width > ctx.params.motion.max_grasp_width:
        raise ActionFailed(
            "too_wide",
            f"{obj.name} is {width * 100:.1f} cm wide; the gripper grasps at most "
            f"{ctx.params.motion.max_grasp_width * 100:.1f} cm",
        )


def pick(ctx: ActionContext, obj: PerceivedObject) -> tuple[str, Pose, float | None]:
    """Picks ``obj`` with the arm on its side (the other as fallback).

    Returns:
        (the arm used, T_hand_obj: the object's pose in the hand frame as the camera saw it
        after the lift, its tilt since the grasp (rad; None: too little seen to judge)).

    Raises:
        ActionFailed: out of reach of both arms, too wide, or the grasp closed on nothing.
    """
    check_graspable(obj, ctx)
    ctx.plan_phases(PICK_PHASES)
    ctx.begin("approach")
    failures = []
    for side in arms_for(obj.position[1]):
        for turn in grasp_turns(obj, ctx):
            grasp = grasp_pose(obj, ctx, turn)
            above = grasp.translated(dz=ctx.params.motion.approach)
            ctx.motion.sync_scene(ctx.world)
            try:
                approach = ctx.plan_to(side, above, what=f"above {obj.name}")
            except ActionFailed as e:
                failures.append((side, e))
                continue
            # The whole grasp is planned before the robot moves: the descent from the planned
            # pre-grasp state must be free too, or the next grasp or arm is tried.
            ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))
            planned = end_state(ctx.joint_state(), approach)
            grasp = aligned(grasp, ctx.planned_hand_pose(side, planned))
            if not ctx.line_is_free(side, planned, [grasp]):
                hits = ctx.blocking_names(side, grasp)
                why = f"the {side} hand would hit {' and '.join(hits)} on the way down to {obj.name}" if hits \
                    else f"the way down to {obj.name} is blocked"
                failures.append((side, ActionFailed("blocked", why)))
                continue
            ctx.motion.sync_scene(ctx.world)
            ctx.open_gripper(side)
            ctx.execute(approach)
            return (side, *_grasp_and_lift(ctx, side, obj, grasp))
    raise _out_of_reach(obj.name, failures)


def _grasp_and_lift(ctx: ActionContext, side: str, obj: PerceivedObject, grasp: Pose) -> tuple[Pose, float | None]:
    ctx.begin("descend")
    ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))  # the fingers end up around the object
    ctx.move_line(side, [grasp], what=f"down to {obj.name}")
    ctx.begin("grasp")
    if not ctx.close_gripper(side):
        ctx.open_gripper(side)
        ctx.move_line(side, [grasp.translated(dz=ctx.params.motion.lift)], what="up", collisions=False)
        ctx.go_ready(side)
        raise ActionFailed("grasp_failed", f"could not grasp {obj.name}: the fingers did not close on it")
    t_hand_obj = grasp.inverse() * Pose(obj.position, obj.orientation)
    ctx.world.set_held(obj)
    ctx.motion.attach(side, obj, t_hand_obj)
    ctx.begin("lift")
    ctx.motion.sync_scene(ctx.world)
    ctx.move_line(side, [grasp.translated(dz=ctx.params.motion.lift)], what=f"up with {obj.name}", collisions=False)
    t_hand_obj, tilt = _look_in_hand(ctx, side, obj, t_hand_obj)
    ctx.begin("return")
    ctx.go_ready(side)
    return t_hand_obj, tilt  # that the object is in the fingers and upright is verified after the action (Held)


def _look_in_hand(ctx: ActionContext, side: str, obj: PerceivedObject, t_hand_obj: Pose) -> tuple[Pose, float | None]:
    """At the lift pose (the hand over the table in the camera's view; at ready it is not): how
    far the object turned in the grasp. An object that turned more than the tolerance is
    attached to the planning scene as it hangs now. Returns (T_hand_obj, tilt or None)."""
    seen = measure_tilt(ctx.camera.capture(), ctx.hand_pose(side), t_hand_obj, tuple(obj.size),
                        ctx.robot.gripper_width(side), round_=is_round(obj.name))
    if seen is None:
        ctx.log("debug", f"the tilt of {obj.id} in the {side} hand was not judged: too little of it is seen")
        return t_hand_obj, None
    ctx.log("debug", f"{obj.id} in the {side} hand: turned {math.degrees(seen.turn):.1f} deg from {seen.points} "
                     f"points over {seen.height * 100:.1f} cm (mean gap {seen.gap * 1000:.1f} mm)")
    if seen.tilt > ctx.params.verify.held_tilt:
        t_hand_obj = seen.in_hand(t_hand_obj)
        ctx.motion.attach(side, obj, t_hand_obj)
    return t_hand_obj, seen.tilt


def ensure_holding(ctx: ActionContext, side: str, obj: PerceivedObject) -> None:
    """Raises ActionFailed when the gripper's fingers have closed on nothing: the object slipped."""
    if ctx.robot.gripper_width(side) <= HOLDING_MIN_WIDTH:
        raise ActionFailed("dropped", f"{obj.name} slipped out of the {side} gripper")


def _out_of_reach(name: str, failures: list[tuple[str, ActionFailed]]) -> ActionFailed:
    if failures and all(e.code == "unreachable" for _, e in failures):
        return ActionFailed("unreachable", f"{name} is out of reach of both arms")
    first = failures[0][1]
    details = "; ".join(sorted({f"{s} arm: {e.message}" for s, e in failures}))
    return ActionFailed(first.code, f"cannot pick {name}: {details}")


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


def stack_goal(ctx: ActionContext, held: PerceivedObject, base: PerceivedObject, orientation: int) -> Pose:
    """The held object's pose on top of ``base``, aligned (0) or turned 90° (1)."""
    top = base.position[2] + base.size[2] / 2
    z = top + held.size[2] / 2 + ctx.params.motion.release_clearance
    yaw = base.yaw + orientation * math.pi / 2
    return Pose.from_xyz_rpy(base.position[0], base.position[1], z, 0, 0, yaw)


def place_goal(ctx: ActionContext, held: PerceivedObject, x: float, y: float, yaw: float) -> Pose:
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
    return _put(ctx, side, held, t_hand_obj, place_goal(ctx, held, x, y, yaw), f"to {show_xy(x, y)}")


def stack(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose,
          base: PerceivedObject, orientation: int) -> PerceivedObject:
    """Puts the held object on top of ``base``, aligned with it (orientation 0) or turned by 90°
    about the vertical (orientation 1)."""
    goal = stack_goal(ctx, held, base, orientation)
    placed = _put(ctx, side, held, t_hand_obj, goal, f"onto {base.name}", ignore=(base.id,))
    ctx.world.stack_on(held.id, base.id)
    return placed


def _put(ctx: ActionContext, side: str, held: PerceivedObject, t_hand_obj: Pose, object_goal: Pose,
         where: str, ignore: tuple[str, ...] = ()) -> PerceivedObject:
    ctx.plan_phases(PUT_PHASES)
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
