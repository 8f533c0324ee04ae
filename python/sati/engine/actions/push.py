"""push(object, x, y, yaw) and use_as_tool(target, x, y): straight-line pushes near the table,
with the closed fingers or with the held object."""

from __future__ import annotations

import math

import numpy as np

from sati.engine.arms import arms_for
from sati.engine.context import ActionContext, end_state, top_down
from sati.engine.errors import ActionFailed
from sati.engine.footprint import half_extent_along
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject

PHASES = ["approach", "descend", "push", "retreat"]
#: Half the thickness of the closed fingertips along the push (m).
FINGER_HALF_THICKNESS = 0.012
#: Box padding (m) while the hand or the tool moves just above the table.
CONTACT_PADDING = 0.002


def _direction(obj: PerceivedObject, x: float, y: float) -> tuple[np.ndarray, float]:
    d = np.array([x - obj.position[0], y - obj.position[1]])
    distance = float(np.linalg.norm(d))
    if distance < 0.005:
        raise ActionFailed("nothing_to_do", f"{obj.name} is already at the target")
    return d / distance, distance


def _check_target(ctx: ActionContext, obj: PerceivedObject, x: float, y: float) -> None:
    table = ctx.world.table
    if table is None:
        raise ActionFailed("no_table", "no table has been perceived")
    if not table.contains(x, y, ctx.params.table_margin):
        raise ActionFailed("target_off_table", f"the push target ({x:.2f}, {y:.2f}) for {obj.name} is off the table")


def push_poses(ctx: ActionContext, obj: PerceivedObject, x: float, y: float) -> tuple[np.ndarray, Pose, Pose]:
    """(push direction, hand pose at the push start, hand pose at its end) for pushing ``obj``'s
    centre to (x, y) with the closed fingers."""
    _check_target(ctx, obj, x, y)
    u, _ = _direction(obj, x, y)
    reach = half_extent_along(obj, u) + FINGER_HALF_THICKNESS
    m = ctx.params.motion
    table_z = ctx.world.table.height  # type: ignore[union-attr]
    hand_yaw = math.atan2(u[1], u[0])  # fingers side by side across the push: a wide pad
    start = np.array(obj.position[:2]) - u * (reach + m.push_standoff)
    end = np.array([x, y]) - u * reach + u * m.push_overshoot
    return (u, top_down(start[0], start[1], table_z + m.push_height, hand_yaw),
            top_down(end[0], end[1], table_z + m.push_height, hand_yaw))


def tool_poses(ctx: ActionContext, tool: PerceivedObject, t_hand_obj: Pose, target: PerceivedObject,
               x: float, y: float) -> tuple[np.ndarray, Pose, Pose]:
    """(push direction, hand pose at the start, hand pose at the end) for pushing ``target``'s
    centre to (x, y) with the long side of the held ``tool``."""
    _check_target(ctx, target, x, y)
    u, _ = _direction(target, x, y)
    m = ctx.params.motion
    table_z = ctx.world.table.height  # type: ignore[union-attr]
    reach = half_extent_along(target, u) + min(tool.size[0], tool.size[1]) / 2
    tool_yaw = math.atan2(u[1], u[0]) + math.pi / 2  # the tool's long (x) axis across the push
    tool_z = table_z + tool.size[2] / 2 + m.tool_clearance
    start = np.array(target.position[:2]) - u * (reach + m.tool_standoff)
    end = np.array([x, y]) - u * reach + u * m.push_overshoot
    return (u, Pose.from_xyz_rpy(start[0], start[1], tool_z, 0, 0, tool_yaw) * t_hand_obj.inverse(),
            Pose.from_xyz_rpy(end[0], end[1], tool_z, 0, 0, tool_yaw) * t_hand_obj.inverse())


def push(ctx: ActionContext, obj: PerceivedObject, x: float, y: float, yaw: float | None = None) -> tuple[str, PerceivedObject]:
    """Pushes ``obj`` so that its centre ends at (x, y), with the closed fingers.

    The push is a straight line, so the object's yaw is kept roughly as it is; ``yaw`` is
    recorded for the world model's expectation only.

    Returns:
        (the arm used, the object where it is expected to be).
    """
    u, contact, finish = push_poses(ctx, obj, x, y)
    failures = []
    for side in push_arms(obj, x, y):
        try:
            _sweep(ctx, side, obj, contact, finish, u, close_fingers=True)
        except ActionFailed as e:
            if ctx.phase in ("approach",) and e.code in ("unreachable", "timeout", "goal_in_collision", "blocked"):
                failures.append((side, e))
                continue
            raise
        expected = _moved(obj, x, y, yaw)
        ctx.world.expect(obj.id, expected.position)
        return side, expected
    if all(e.code == "unreachable" for _, e in failures):
        raise ActionFailed("unreachable", f"{obj.name} cannot be pushed to ({x:.2f}, {y:.2f}): out of reach of both arms")
    raise ActionFailed(failures[0][1].code, "; ".join(f"{s} arm: {e.message}" for s, e in failures))


def use_as_tool(ctx: ActionContext, side: str, tool: PerceivedObject, t_hand_obj: Pose,
                target: PerceivedObject, x: float, y: float) -> PerceivedObject:
    """Pushes ``target`` towards (x, y) with the long side of the held object.

    The held object is part of the hand's collision geometry throughout (it is attached in the
    planning scene since the pick). Returns the target where it is expected to be.
    """
    u, contact, finish = tool_poses(ctx, tool, t_hand_obj, target, x, y)
    _sweep(ctx, side, target, contact, finish, u, close_fingers=False)
    expected = _moved(target, x, y, None)
    ctx.world.expect(target.id, expected.position)
    return expected


def _sweep(ctx: ActionContext, side: str, obj: PerceivedObject, contact: Pose, finish: Pose,
           u: np.ndarray, *, close_fingers: bool) -> None:
    """Above the start, down, the push, back off, up, ready. The pusher (fingers or a held box) is
    symmetric under a half turn about the vertical, so both hand orientations are planned
    before anything moves, and the first whose whole straight-line part is feasible is used."""
    m = ctx.params.motion
    ctx.plan_phases(PHASES)
    ctx.begin("approach")
    half_turn = Pose.from_xyz_rpy(0, 0, 0, 0, 0, math.pi)
    failures: list[ActionFailed] = []
    for c, f in ((contact, finish), (_turned(contact, half_turn), _turned(finish, half_turn))):
        ctx.motion.sync_scene(ctx.world)
        try:
            approach = ctx.plan_to(side, c.translated(dz=m.approach), what=f"above the push start behind {obj.name}",
                                   symmetric=False)
        except ActionFailed as e:
            failures.append(e)
            continue
        with ctx.motion.padding_of(CONTACT_PADDING):
            ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))
            feasible = ctx.line_is_free(side, end_state(ctx.joint_state(), approach), [c, f])
        if not feasible:
            failures.append(ActionFailed("blocked", f"the push of {obj.name} is blocked"))
            continue
        ctx.motion.sync_scene(ctx.world)
        if close_fingers:
            ctx.close_gripper(side)
        ctx.execute(approach)
        _push(ctx, side, obj, c, f, u)
        return
    raise failures[0] if len({e.code for e in failures}) == 1 else ActionFailed(
        failures[-1].code, "; ".join(e.message for e in failures))


def _turned(pose: Pose, half_turn: Pose) -> Pose:
    """The hand pose turned by a half turn about the world vertical through its tool point."""
    return Pose(pose.position, (half_turn * Pose((0, 0, 0), pose.orientation)).orientation)


def _push(ctx: ActionContext, side: str, obj: PerceivedObject, contact: Pose, finish: Pose, u: np.ndarray) -> None:
    m = ctx.params.motion
    with ctx.motion.padding_of(CONTACT_PADDING):  # the push runs a few millimetres above the table
        ctx.begin("descend")
        ctx.move_line(side, [contact], what=f"down behind {obj.name}", contact=True)
        ctx.begin("push")
        ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))  # contact with the pushed object is the point
        ctx.move_line(side, [finish], what=f"pushing {obj.name}", contact=True)
    ctx.begin("retreat")
    back = finish.translated(dx=-u[0] * m.push_standoff, dy=-u[1] * m.push_standoff)
    ctx.motion.sync_scene(ctx.world)
    ctx.retreat(side, [back, back.translated(dz=m.approach)], what="back from the push")


def push_arms(obj: PerceivedObject, x: float, y: float) -> tuple[str, str]:
    return arms_for((obj.position[1] + y) / 2)


def _moved(obj: PerceivedObject, x: float, y: float, yaw: float | None) -> PerceivedObject:
    orientation = obj.orientation if yaw is None else Pose.from_xyz_rpy(0, 0, 0, 0, 0, yaw).orientation
    return PerceivedObject(id=obj.id, name=obj.name, position=(x, y, obj.position[2]), orientation=orientation,
                           size=obj.size, color=obj.color, point_count=obj.point_count)
