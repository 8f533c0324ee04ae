"""push(object, x, y, yaw) and use_as_tool(target, x, y): straight-line pushes near the table,
with the closed fingers or with the held object."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from sati.engine.actions.base import Action, ArgField, Outcome, first_motion, show_xy
from sati.engine.arms import arms_for
from sati.engine.context import ActionContext, end_state, top_down
from sati.engine.errors import ActionFailed
from sati.engine.footprint import half_extent_along
from sati.engine.motion import PlanningFailed
from sati.engine.poses import Pose
from sati.engine.recovery import return_to_ready
from sati.engine.types import PerceivedObject, State
from sati.engine.verification import Pushed, seen_as

if TYPE_CHECKING:
    from sati.engine.history import HistoryEntry, Snapshot
    from sati.engine.workspace import Workspace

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


def _check_target(ctx: ActionContext | Workspace, obj: PerceivedObject, x: float, y: float) -> None:
    table = ctx.world.table
    if table is None:
        raise ActionFailed("no_table", "no table has been perceived")
    if not table.contains(x, y, ctx.params.table_margin):
        raise ActionFailed("target_off_table", f"the push target {show_xy(x, y)} for {obj.name} is off the table")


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
               x: float, y: float, shift: float = 0.0) -> tuple[np.ndarray, Pose, Pose]:
    """(push direction, hand pose at the start, hand pose at the end) for pushing ``target``'s
    centre to (x, y) with the long side of the held ``tool``, whose centre is ``shift`` along
    its long axis from the line through the target's centre (see :func:`tool_shifts`). When the
    front finger, which stands FINGER_PROTRUSION proud of the tool, meets the target (a target
    taller than the fingertips, in front of them), the finger is the pusher."""
    _check_target(ctx, target, x, y)
    u, _ = _direction(target, x, y)
    m = ctx.params.motion
    table_z = ctx.world.table.height  # type: ignore[union-attr]
    tool_yaw = math.atan2(u[1], u[0]) + math.pi / 2  # the tool's long (x) axis across the push
    tool_z = table_z + tool.size[2] / 2 + m.tool_clearance
    across = np.array([-u[1], u[0]])

    def hand_at(xy: np.ndarray) -> Pose:
        return Pose.from_xyz_rpy(xy[0], xy[1], tool_z, 0, 0, tool_yaw) * t_hand_obj.inverse()

    reach = half_extent_along(target, u) + min(tool.size[0], tool.size[1]) / 2
    fingertips_z = hand_at(np.zeros(2)).position[2]
    beside = abs(shift) >= half_extent_along(target, across) + FINGER_HALF_WIDTH
    if not beside and table_z + target.size[2] > fingertips_z:
        reach += FINGER_PROTRUSION
    start = np.array(target.position[:2]) - u * (reach + m.tool_standoff) + across * shift
    end = np.array([x, y]) - u * reach + u * m.push_overshoot + across * shift
    return u, hand_at(start), hand_at(end)


#: Half the width of a finger along the held tool's long side (m) ...
FINGER_HALF_WIDTH = 0.011
#: ... and how far the outer face of the front finger stands proud of the tool's side (m).
FINGER_PROTRUSION = 0.012
#: A shifted tool still covers the target's face by this much at its end (m) ...
TOOL_COVER_MARGIN = 0.01
#: ... and the fingers pass the target's side by this much (m).
FINGER_MARGIN = 0.01


def tool_shifts(tool: PerceivedObject, target: PerceivedObject, u: np.ndarray) -> tuple[float, ...]:
    """Where along the held tool's long side it meets the target, in the order tried. The
    fingers hold the tool across its long side, so at its centre the front finger, narrow and
    proud of the tool, pushes a target taller than the fingertips like a point and turns it.
    Shifted along the tool so that the fingers pass beside the target while the tool still
    covers its whole face, the push is flat and does not turn it; then the other end; then the
    centre (a tool too short for that, or a neighbour in the way of both ends)."""
    half_across = half_extent_along(target, np.array([-u[1], u[0]]))
    beside = half_across + FINGER_HALF_WIDTH + FINGER_MARGIN
    covering = max(tool.size[0], tool.size[1]) / 2 - half_across - TOOL_COVER_MARGIN
    if covering < beside:
        return (0.0,)
    shift = (beside + covering) / 2
    return (shift, -shift, 0.0)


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
            _sweep(ctx, side, obj, [(contact, finish)], u, close_fingers=True)
        except ActionFailed as e:
            if ctx.phase in ("approach",) and e.code in ("unreachable", "timeout", "goal_in_collision", "blocked"):
                failures.append((side, e))
                continue
            raise
        expected = _moved(obj, x, y, yaw)
        ctx.world.expect(obj.id, expected.position)
        return side, expected
    if all(e.code == "unreachable" for _, e in failures):
        raise ActionFailed("unreachable", f"{obj.name} cannot be pushed to {show_xy(x, y)}: out of reach of both arms")
    raise ActionFailed(failures[0][1].code, "; ".join(f"{s} arm: {e.message}" for s, e in failures))


def use_as_tool(ctx: ActionContext, side: str, tool: PerceivedObject, t_hand_obj: Pose,
                target: PerceivedObject, x: float, y: float) -> PerceivedObject:
    """Pushes ``target`` towards (x, y) with the long side of the held object.

    The held object is part of the hand's collision geometry throughout (it is attached in the
    planning scene since the pick). Returns the target where it is expected to be.
    """
    u, _, _ = tool_poses(ctx, tool, t_hand_obj, target, x, y)
    starts = [tool_poses(ctx, tool, t_hand_obj, target, x, y, shift)[1:] for shift in tool_shifts(tool, target, u)]
    _sweep(ctx, side, target, starts, u, close_fingers=False)
    expected = _moved(target, x, y, None)
    ctx.world.expect(target.id, expected.position)
    return expected


def _sweep(ctx: ActionContext, side: str, obj: PerceivedObject, starts: list[tuple[Pose, Pose]],
           u: np.ndarray, *, close_fingers: bool) -> None:
    """Above the start, down, the push, back off, up, ready. ``starts`` are the (contact, finish)
    hand poses to try in turn. The pusher (fingers or a held box) is symmetric under a half turn
    about the vertical, so both hand orientations of each are planned before anything moves,
    and the first whose whole straight-line part is feasible is used."""
    m = ctx.params.motion
    ctx.plan_phases(PHASES)
    ctx.begin("approach")
    half_turn = Pose.from_xyz_rpy(0, 0, 0, 0, 0, math.pi)
    failures: list[ActionFailed] = []
    for c, f in [turn for contact, finish in starts
                 for turn in ((contact, finish), (_turned(contact, half_turn), _turned(finish, half_turn)))]:
        ctx.motion.sync_scene(ctx.world)
        try:
            approach = ctx.plan_to(side, c.translated(dz=m.approach), what=f"above the push start behind {obj.name}",
                                   symmetric=False)
        except ActionFailed as e:
            failures.append(e)
            continue
        above = end_state(ctx.joint_state(), approach)
        with ctx.motion.padding_of(CONTACT_PADDING):
            # As the motions will run: down with the object an obstacle, then the push into it.
            ctx.motion.sync_scene(ctx.world)
            down = ctx.line_is_free(side, above, [c])
            ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))
            feasible = down and ctx.line_is_free(side, above, [c, f])
        if not down:
            failures.append(ActionFailed("blocked", f"the {side} hand cannot go down behind {obj.name} without "
                                                    "touching it or a neighbour"))
            continue
        if not feasible:
            hits = sorted({n for pose in (c, f) for n in ctx.blocking_names(side, pose) if n != obj.name})
            failures.append(ActionFailed("blocked", f"the {side} hand would hit {' and '.join(hits)} pushing {obj.name}"
                                         if hits else f"the push of {obj.name} is blocked"))
            continue
        ctx.motion.sync_scene(ctx.world)
        if close_fingers:
            ctx.close_gripper(side)
        ctx.execute(approach)
        _push(ctx, side, obj, c, f, u, close_fingers=close_fingers)
        return
    messages = list(dict.fromkeys(e.message for e in failures))
    raise failures[0] if len(messages) == 1 else ActionFailed(
        failures[0].code if len({e.code for e in failures}) == 1 else failures[-1].code, "; ".join(messages))


def _turned(pose: Pose, half_turn: Pose) -> Pose:
    """The hand pose turned by a half turn about the world vertical through its tool point."""
    return Pose(pose.position, (half_turn * Pose((0, 0, 0), pose.orientation)).orientation)


def _push(ctx: ActionContext, side: str, obj: PerceivedObject, contact: Pose, finish: Pose, u: np.ndarray, *,
          close_fingers: bool) -> None:
    m = ctx.params.motion
    with ctx.motion.padding_of(CONTACT_PADDING):  # the push runs a few millimetres above the table
        ctx.begin("descend")
        ctx.move_line(side, [contact], what=f"down behind {obj.name}", contact=True)
        ctx.begin("push")
        ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))  # contact with the pushed object is the point
        with _slowly(ctx.motion, PUSH_SPEED_SHARE):
            ctx.move_line(side, [finish], what=f"pushing {obj.name}", contact=True)
    ctx.begin("retreat")
    standoff = m.push_standoff if close_fingers else m.tool_standoff
    back = finish.translated(dx=-u[0] * standoff, dy=-u[1] * standoff)
    ctx.motion.sync_scene(ctx.world)
    _withdraw(ctx, side, obj, back, m.approach)


#: The push itself runs at this share of the operator's speed: an object hit at full line speed
#: slid on 1-2 cm after the pusher stopped (the slide grows with the square of the speed).
PUSH_SPEED_SHARE = 0.3


@contextmanager
def _slowly(motion: Any, share: float) -> Iterator[None]:
    """Plans the enclosed motions at ``share`` of the operator's speed setting."""
    speed = motion.speed_scaling
    motion.speed_scaling = speed * share
    try:
        yield
    finally:
        motion.speed_scaling = speed


#: Shares of the lift tried in turn after a push, as far as the arm reaches straight up.
LIFT_SHARES = (1.0, 0.5, 0.25)


def _withdraw(ctx: ActionContext, side: str, obj: PerceivedObject, back: Pose, up: float) -> None:
    """Leaves the pushed object: straight back to ``back``, straight up by ``up`` (or as much of
    it as the arm reaches), then ready. A joint-space plan from the contact itself could sweep
    the pusher through the object, which may lie a little beyond where the world model expects
    it; once the pusher is back and above it, the object no longer matters to the way out."""
    withdrawn = False
    try:
        ctx.move_line(side, [back], what="back from the push", collisions=False, contact=True)
        for share in LIFT_SHARES:
            try:
                ctx.move_line(side, [ctx.hand_pose(side).translated(dz=up * share)], what="up from the push",
                              collisions=False, contact=True)
            except ActionFailed as e:
                ctx.log("debug", f"{e.message} ({share:.0%} of the lift); trying less")
                continue
            withdrawn = True
            break
    except ActionFailed as e:
        ctx.log("debug", f"{e.message}; going on to ready from here")
    try:
        ctx.go_ready(side, leaving_contact=True)
    except ActionFailed as e:
        if not withdrawn or e.code != "start_in_collision":
            raise
        ctx.motion.sync_scene(ctx.world, ignore=(obj.id,))  # back and above it: it no longer blocks the way
        ctx.go_ready(side, leaving_contact=True)


def push_arms(obj: PerceivedObject, x: float, y: float) -> tuple[str, str]:
    return arms_for((obj.position[1] + y) / 2)


def _moved(obj: PerceivedObject, x: float, y: float, yaw: float | None) -> PerceivedObject:
    orientation = obj.orientation if yaw is None else Pose.from_xyz_rpy(0, 0, 0, 0, 0, yaw).orientation
    return PerceivedObject(id=obj.id, name=obj.name, position=(x, y, obj.position[2]), orientation=orientation,
                           size=obj.size, color=obj.color, point_count=obj.point_count)


#: An object that moved less than this during an interrupted push is left where it is (m).
MOVED = 0.01
#: Corrective pushes after a push when the camera sees the object short of the target ...
CORRECTIONS = 2
#: ... by more than this share of the tolerance.
SETTLE_SHARE = 0.6


def reachable(ws: Workspace, sides: tuple[str, ...], poses: list[Pose], refusal: str) -> tuple[bool, str]:
    """(True, arm) when one of ``sides`` reaches every pose (IK, collisions ignored: the push
    itself touches the object), else (False, refusal)."""
    for side in sides:
        seed = ws.robot.joint_state()
        try:
            for pose in poses:
                seed = {**seed, **ws.motion.ik(side, pose, seed, check_collision=False)}
        except PlanningFailed:
            continue
        return True, f"{side} arm"
    return False, refusal


def push_back(ws: Workspace, ctx: ActionContext, action: str, was: PerceivedObject, tolerance: float,
              known: set[str]) -> None:
    """Closed loop for undo: the object pushed on until it is seen within ``tolerance`` of
    where it was (see :func:`settle`)."""
    settle(ws, ctx, action, was, (was.position[0], was.position[1]), tolerance, known)


def settle(ws: Workspace, ctx: ActionContext, action: str, obj: PerceivedObject, goal: tuple[float, float],
           tolerance: float, known: set[str]) -> None:
    """Closed loop after a push: while the object is seen farther than most of ``tolerance``
    from ``goal``, push it again from where it is seen (at most CORRECTIONS times). A push
    with friction ends a little short, aside or, when the object slides on after the pusher
    stops, beyond; the camera says by how much. The slide seen after one push is allowed for
    in the aim of the next (it aims short by that much), so the corrections do not swing the
    object from one side of the goal to the other."""
    aim, start = np.array(goal, dtype=float), np.array(obj.position[:2], dtype=float)
    for _ in range(CORRECTIONS):
        ws.perceive(ctx)
        seen = seen_as(ws, obj, known)
        if seen is None:
            return
        off = math.dist(seen.position[:2], goal)
        if off <= tolerance * SETTLE_SHARE or off < 0.006:
            return
        now = np.array(seen.position[:2], dtype=float)
        slide = max(float((now - aim) @ _unit(aim - start)), 0.0)  # how far it went past the last aim
        aim = _aim(now, np.array(goal, dtype=float), slide)
        ctx.log("info", f"{seen.name} is {off * 100:.0f} cm from the target; pushing it the rest of the way")
        try:
            push_again(ws, ctx, action, seen, float(aim[0]), float(aim[1]))
        except ActionFailed as e:
            ctx.log("debug", f"the corrective push of {seen.id} failed: {e.code}: {e.message}")
            return_to_ready(ws, ctx)
            return  # what was achieved is verified as it is
        start = now


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else v


def _aim(now: np.ndarray, goal: np.ndarray, slide: float) -> np.ndarray:
    """The point to push to from ``now`` so that an object sliding on by ``slide`` stops at
    ``goal`` (the goal itself when the push would be too short to allow for it)."""
    d = goal - now
    distance = float(np.linalg.norm(d))
    if distance - slide < 0.01:
        return goal
    return goal - _unit(d) * slide


def push_again(ws: Workspace, ctx: ActionContext, action: str, obj: PerceivedObject, x: float, y: float) -> None:
    """One more push of ``obj`` to (x, y): with the fingers ("push") or the held tool."""
    if action == "push":
        push(ctx, obj, x, y)
    else:
        side, tool, t_hand_obj = ws.holding()
        use_as_tool(ctx, side, tool, t_hand_obj, obj, x, y)


@dataclass(frozen=True)
class PushArgs:
    id: str                   #: the object to push
    x: float                  #: where its centre should end, world frame (m)
    y: float
    yaw: float | None = None  #: recorded only: a straight push keeps the yaw roughly as it is


class Push(Action):
    """Push an object so that its centre ends at (x, y), with the closed fingers (state ready)."""

    name = "push"
    label = "Push"
    states = (State.READY,)
    fields = (ArgField("id", "id", doc="the object to push"), ArgField("x", "number", doc="target x (m, world)"),
              ArgField("y", "number", doc="target y (m, world)"),
              ArgField("yaw", "number", required=False, doc="recorded only (rad)"))
    Args = PushArgs
    needs_object = "id"

    def check(self, ws: Workspace, args: PushArgs) -> None:
        obj = ws.object(args.id)
        _check_target(ws, obj, args.x, args.y)
        _direction(obj, args.x, args.y)

    def feasibility(self, ws: Workspace, ctx: ActionContext, args: PushArgs) -> tuple[bool, str]:
        obj = ws.object(args.id)
        _, contact, finish = push_poses(ctx, obj, args.x, args.y)
        return reachable(ws, push_arms(obj, args.x, args.y), [contact.translated(dz=ctx.params.motion.approach), finish],
                         f"{obj.name} cannot be pushed to {show_xy(args.x, args.y)}: out of reach of both arms")

    def preview(self, ws: Workspace, ctx: ActionContext, args: PushArgs) -> list[Any]:
        obj = ws.object(args.id)
        _, contact, _ = push_poses(ctx, obj, args.x, args.y)
        return first_motion(ws, push_arms(obj, args.x, args.y), contact.translated(dz=ctx.params.motion.approach),
                            f"behind {obj.name}")

    def perform(self, ws: Workspace, ctx: ActionContext, args: PushArgs, before: Snapshot) -> Outcome:
        obj = ws.object(args.id)
        side, _ = push(ctx, obj, args.x, args.y, args.yaw)
        others = frozenset(o.id for o in before.objects if o.id != obj.id)
        settle(ws, ctx, "push", obj, (args.x, args.y), ws.params.verify.push_target, set(others))
        return Outcome(State.READY, side, obj, Pushed(obj, args.x, args.y, others))

    def inverse(self, entry: HistoryEntry) -> tuple[str, dict[str, Any]] | None:
        was = entry.subject_before
        return None if was is None else ("push", {"id": was.id, "x": was.position[0], "y": was.position[1],
                                                  "yaw": was.yaw})

    def revert(self, ws: Workspace, ctx: ActionContext, args: PushArgs, before: Snapshot) -> None:
        _revert_push(ws, ctx, "push", args.id, before)


def _revert_push(ws: Workspace, ctx: ActionContext, action: str, subject_id: str, before: Snapshot) -> None:
    was = next((o for o in before.objects if o.id == subject_id), None)
    if was is None:
        return
    ws.perceive(ctx)
    now = seen_as(ws, was, {o.id for o in before.objects if o.id != subject_id})
    if now is not None and math.dist(was.position[:2], now.position[:2]) > MOVED:
        push_again(ws, ctx, action, now, was.position[0], was.position[1])


@dataclass(frozen=True)
class UseAsToolArgs:
    target_id: str  #: the object to push with the held one
    x: float        #: where the target's centre should end, world frame (m)
    y: float


class UseAsTool(Action):
    """Push another object with the held one (state tooled)."""

    name = "use_as_tool"
    label = "Use as a tool"
    states = (State.TOOLED,)
    fields = (ArgField("target_id", "id", doc="the object to push with the held one"),
              ArgField("x", "number", doc="target x (m, world)"), ArgField("y", "number", doc="target y (m, world)"))
    Args = UseAsToolArgs
    needs_object = "target_id"

    def check_subject(self, ws: Workspace, object_id: str) -> None:
        _, held, _ = ws.holding()
        if object_id == held.id:
            raise ActionFailed("invalid_target", f"{held.name} cannot push itself: choose another object")
        super().check_subject(ws, object_id)

    def check(self, ws: Workspace, args: UseAsToolArgs) -> None:
        self.check_subject(ws, args.target_id)
        target = ws.object(args.target_id)
        _check_target(ws, target, args.x, args.y)
        _direction(target, args.x, args.y)

    def feasibility(self, ws: Workspace, ctx: ActionContext, args: UseAsToolArgs) -> tuple[bool, str]:
        target = ws.object(args.target_id)
        side, held, t_hand_obj = ws.holding()
        _, contact, finish = tool_poses(ctx, held, t_hand_obj, target, args.x, args.y)
        return reachable(ws, (side,), [contact.translated(dz=ctx.params.motion.approach), finish],
                         f"{target.name} cannot be pushed to {show_xy(args.x, args.y)}: out of reach of "
                         f"the {side} arm")

    def preview(self, ws: Workspace, ctx: ActionContext, args: UseAsToolArgs) -> list[Any]:
        target = ws.object(args.target_id)
        side, held, t_hand_obj = ws.holding()
        _, contact, _ = tool_poses(ctx, held, t_hand_obj, target, args.x, args.y)
        return first_motion(ws, (side,), contact.translated(dz=ctx.params.motion.approach), f"behind {target.name}")

    def perform(self, ws: Workspace, ctx: ActionContext, args: UseAsToolArgs, before: Snapshot) -> Outcome:
        side, held, t_hand_obj = ws.holding()
        target = ws.object(args.target_id)
        use_as_tool(ctx, side, held, t_hand_obj, target, args.x, args.y)
        others = frozenset(o.id for o in before.objects if o.id != target.id)
        settle(ws, ctx, "use_as_tool", target, (args.x, args.y), ws.params.verify.push_target, set(others))
        return Outcome(State.TOOLED, side, target, Pushed(target, args.x, args.y, others), t_hand_obj)

    def inverse(self, entry: HistoryEntry) -> tuple[str, dict[str, Any]] | None:
        was = entry.subject_before
        return None if was is None else ("use_as_tool", {"target_id": was.id, "x": was.position[0],
                                                         "y": was.position[1]})

    def revert(self, ws: Workspace, ctx: ActionContext, args: UseAsToolArgs, before: Snapshot) -> None:
        _revert_push(ws, ctx, "use_as_tool", args.target_id, before)
