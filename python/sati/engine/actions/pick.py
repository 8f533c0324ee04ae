"""pick(object): over the object's top, down, close the fingers, lift, back to ready."""

from __future__ import annotations

import math

from sati.engine.arms import arms_for
from sati.engine.context import ActionContext, aligned, end_state
from sati.engine.errors import ActionFailed
from sati.engine.offsets import OFFSETS, grasp_depth
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject

PHASES = ["approach", "descend", "grasp", "lift", "return"]


#: The fingers of a hand that holds something stay at least this far apart (m).
HOLDING_MIN_WIDTH = 0.004
#: Objects whose in-plane sides differ by less than this ratio may also be grasped across x.
SQUARE_RATIO = 1.4


def grasp_pose(obj: PerceivedObject, ctx: ActionContext, turn: float = 0.0) -> Pose:
    """T_ee = T_obj * T_offset("grasp"), with the fingertip depth suited to the object's height;
    ``turn`` rotates the grasp about the vertical (pi/2: fingers across the object's x axis)."""
    depth = grasp_depth(obj.size[2], ctx.params.motion)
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


def pick(ctx: ActionContext, obj: PerceivedObject) -> tuple[str, Pose]:
    """Picks ``obj`` with the arm on its side (the other as fallback).

    Returns:
        (the arm used, T_hand_obj: the object's pose in the hand frame at the grasp).

    Raises:
        ActionFailed: out of reach of both arms, too wide, or the grasp closed on nothing.
    """
    check_graspable(obj, ctx)
    ctx.plan_phases(PHASES)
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
                failures.append((side, ActionFailed("blocked", f"the descent to {obj.name} is blocked")))
                continue
            ctx.motion.sync_scene(ctx.world)
            ctx.open_gripper(side)
            ctx.execute(approach)
            return side, _grasp_and_lift(ctx, side, obj, grasp)
    raise _out_of_reach(obj.name, failures)


def _grasp_and_lift(ctx: ActionContext, side: str, obj: PerceivedObject, grasp: Pose) -> Pose:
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
    ctx.begin("return")
    ctx.go_ready(side)
    ensure_holding(ctx, side, obj)
    return t_hand_obj


def ensure_holding(ctx: ActionContext, side: str, obj: PerceivedObject) -> None:
    """Raises ActionFailed when the gripper's fingers have closed on nothing: the object slipped."""
    if ctx.sim.gripper_width(side) <= HOLDING_MIN_WIDTH:
        raise ActionFailed("dropped", f"{obj.name} slipped out of the {side} gripper")


def _out_of_reach(name: str, failures: list[tuple[str, ActionFailed]]) -> ActionFailed:
    if failures and all(e.code == "unreachable" for _, e in failures):
        return ActionFailed("unreachable", f"{name} is out of reach of both arms")
    first = failures[0][1]
    details = "; ".join(sorted({f"{s} arm: {e.message}" for s, e in failures}))
    return ActionFailed(first.code, f"cannot pick {name}: {details}")
