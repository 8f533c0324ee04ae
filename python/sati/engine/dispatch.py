"""Running each action inside the engine, undoing it, and reverting an interrupted one."""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

from sati.engine.actions import pick as pick_action
from sati.engine.actions import place as place_action
from sati.engine.actions import push as push_action
from sati.engine.context import ActionContext
from sati.engine.errors import ActionFailed
from sati.engine.history import HistoryEntry, Snapshot
from sati.engine.motion import PlanningFailed
from sati.engine.types import ActionResult, PerceivedObject, State

if TYPE_CHECKING:
    from sati.engine.session import Session

#: A hand lower than this above the table first lifts straight up before planning to ready (m).
ESCAPE_BELOW = 0.25
#: How far that straight lift goes (m).
ESCAPE_LIFT = 0.08
#: A gripper at least this wide (m) is open, not closed on something.
OPEN_WIDTH = 0.075
#: An object that moved less than this during an interrupted push is left where it is (m).
MOVED = 0.01


def gripper_holds(session: Session, side: str) -> bool:
    """The gripper's own sensing: the fingers stopped apart, on something."""
    return session.sim.gripper_width(side) > pick_action.HOLDING_MIN_WIDTH


def _object(session: Session, object_id: Any) -> PerceivedObject:
    if not isinstance(object_id, str):
        raise ActionFailed("invalid_argument", f"an object id must be a string, got {object_id!r}")
    try:
        return session.world.get(object_id)
    except KeyError as e:
        raise ActionFailed("not_found", str(e.args[0])) from None


def _number(args: dict[str, Any], name: str, default: float | None = None) -> float:
    value = args.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ActionFailed("invalid_argument", f"{name} must be a finite number, got {value!r}")
    return float(value)


def _holding(session: Session) -> tuple[str, PerceivedObject, Any]:
    hand = session.motion.holding()
    if hand is None:
        raise ActionFailed("not_holding", "the robot holds nothing")
    return hand


def _entry(action: str, args: dict[str, Any], before: Snapshot, state: State, arm: str | None,
           subject: PerceivedObject | None, **extra: Any) -> HistoryEntry:
    return HistoryEntry(action=action, args=args, result=ActionResult(action=action, ok=True, arm=arm),
                        before=before, after=Snapshot(state, (), None),
                        subject=subject.id if subject else None, subject_before=subject, **extra)


def perform(session: Session, ctx: ActionContext, action: str, args: dict[str, Any],
            before: Snapshot) -> HistoryEntry:
    """Runs one action to its end; returns its history entry (result filled in by the session).

    Raises:
        ActionFailed, Interrupted, CoreError: as the action fails.
    """
    if action == "undo":
        return _undo(session, ctx, before)
    entry = _do(session, ctx, action, args, before)
    session._set_state(entry.after.state)
    _perceive(session, ctx)
    return entry


def _perceive(session: Session, ctx: ActionContext) -> None:
    start = time.monotonic()
    session._perceive()
    ctx.timings.perceive_s += time.monotonic() - start


def _do(session: Session, ctx: ActionContext, action: str, args: dict[str, Any], before: Snapshot) -> HistoryEntry:
    if action == "pick":
        obj = _object(session, args.get("id"))
        side, t_hand_obj = pick_action.pick(ctx, obj)
        return _entry("pick", args, before, State.TOOLED, side, obj, t_hand_obj=t_hand_obj)
    if action == "push":
        obj = _object(session, args.get("id"))
        yaw = args.get("yaw")
        side, _ = push_action.push(ctx, obj, _number(args, "x"), _number(args, "y"),
                                   None if yaw is None else _number(args, "yaw"))
        return _entry("push", args, before, State.READY, side, obj)
    side, held, t_hand_obj = _holding(session)
    if action == "place":
        place_action.place(ctx, side, held, t_hand_obj, _number(args, "x"), _number(args, "y"),
                           _number(args, "yaw", 0.0))
        return _entry("place", args, before, State.READY, side, held, t_hand_obj=t_hand_obj)
    if action == "stack":
        base = _object(session, args.get("on_id"))
        orientation = args.get("orientation", 0)
        if orientation not in (0, 1):
            raise ActionFailed("invalid_argument", f"stack orientation must be 0 or 1, got {orientation!r}")
        place_action.stack(ctx, side, held, t_hand_obj, base, int(orientation))
        return _entry("stack", args, before, State.READY, side, held, t_hand_obj=t_hand_obj)
    if action == "use_as_tool":
        target = _object(session, args.get("target_id"))
        push_action.use_as_tool(ctx, side, held, t_hand_obj, target, _number(args, "x"), _number(args, "y"))
        return _entry("use_as_tool", args, before, State.TOOLED, side, target)
    raise ActionFailed("invalid_argument", f"unknown action {action!r}")


def _last_reversible(session: Session) -> HistoryEntry | None:
    for entry in reversed(session.history):
        if entry.reversible:
            return entry
    return None


def _undo(session: Session, ctx: ActionContext, before: Snapshot) -> HistoryEntry:
    last = _last_reversible(session)
    if last is None:
        raise ActionFailed("nothing_to_undo", "there is nothing to undo")
    if last.before.state == State.EXECUTING or before.state != last.after.state:
        raise ActionFailed("cannot_undo", f"the last {last.action.replace('_', ' ')} cannot be undone "
                                          f"while {before.state.value}")
    inverse_action, inverse_args = inverse(session, last)
    entry = _do(session, ctx, inverse_action, inverse_args, before)
    last.undone = True
    session._set_state(entry.after.state)
    _perceive(session, ctx)
    return HistoryEntry(action="undo", args={"of": last.action, "by": inverse_action, **inverse_args},
                        result=entry.result, before=before, after=entry.after, subject=entry.subject,
                        subject_before=entry.subject_before, t_hand_obj=entry.t_hand_obj)


def inverse(session: Session, entry: HistoryEntry) -> tuple[str, dict[str, Any]]:
    """The action that reverses a history entry, with its arguments."""
    was = entry.subject_before
    assert was is not None
    if entry.action == "pick":
        return "place", {"x": was.position[0], "y": was.position[1], "yaw": was.yaw}
    if entry.action in ("place", "stack"):
        return "pick", {"id": was.id}
    if entry.action == "push":
        return "push", {"id": was.id, "x": was.position[0], "y": was.position[1], "yaw": was.yaw}
    if entry.action == "use_as_tool":
        return "use_as_tool", {"target_id": was.id, "x": was.position[0], "y": was.position[1]}
    raise ActionFailed("cannot_undo", f"{entry.action} cannot be undone")


def revert_interrupted(session: Session, ctx: ActionContext, action: str, args: dict[str, Any],
                       before: Snapshot) -> None:
    """Undo issued during an action: the motion has stopped; put things back as before it."""
    release_unregistered(session)
    return_to_ready(session, ctx)
    hand = session.motion.holding()
    holding = hand is not None and gripper_holds(session, hand[0])
    session._perceive()
    if action == "pick" and holding:
        obj = next((o for o in before.objects if o.id == hand[1].id), hand[1])  # type: ignore[index]
        _do(session, ctx, "place", {"x": obj.position[0], "y": obj.position[1], "yaw": obj.yaw}, before)
    elif action in ("place", "stack") and not holding and before.held is not None:
        _do(session, ctx, "pick", {"id": before.held.id}, before)
    elif action in ("push", "use_as_tool"):
        subject_id = args.get("id") if action == "push" else args.get("target_id")
        was = next((o for o in before.objects if o.id == subject_id), None)
        now = next((o for o in session.world.objects() if o.id == subject_id), None)
        if was is not None and now is not None and math.dist(was.position[:2], now.position[:2]) > MOVED:
            kind = "push" if action == "push" else "use_as_tool"
            key = "id" if kind == "push" else "target_id"
            _do(session, ctx, kind, {key: was.id, "x": was.position[0], "y": was.position[1]}, before)
    hand = session.motion.holding()
    session._set_state(State.TOOLED if hand is not None else State.READY)
    session._perceive()


def release_unregistered(session: Session) -> None:
    """Opens a gripper that closed on something the engine does not count as held (a pick
    stopped while the fingers closed): the object is put down where it is, not carried off."""
    hand = session.motion.holding()
    for side in ("left", "right"):
        if hand is not None and hand[0] == side:
            continue
        if gripper_holds(session, side) and session.sim.gripper_width(side) < OPEN_WIDTH:
            session.sim.open_gripper(side)
            session.events.log("info", f"the {side} gripper had closed on something; it was opened")


def return_to_ready(session: Session, ctx: ActionContext) -> None:
    """Both arms to ready: a hand near the table first lifts straight up, then plans to ready."""
    table = session.world.table
    table_z = table.height if table is not None else 0.75
    for side in ("left", "right"):
        ready = session.sim.ready_positions(side)
        now = session.sim.joint_state()
        if max(abs(now[k] - v) for k, v in ready.items()) < 0.01:
            continue
        hand = ctx.hand_pose(side)
        if hand.position[2] < table_z + ESCAPE_BELOW:
            try:
                ctx.move_line(side, [hand.translated(dz=ESCAPE_LIFT)], what="up", collisions=False)
            except ActionFailed:
                pass  # plan to ready from where it is
        session.motion.sync_scene(session.world)
        ctx.go_ready(side, leaving_contact=True)  # it may have stopped touching something


def feasibility(session: Session, action: str, args: dict[str, Any]) -> tuple[bool, str]:
    """Whether ``action`` with ``args`` can be done now, by checks and planning (no motion)."""
    from sati.engine.arms import arms_for
    from sati.engine.types import ACTIONS_BY_STATE

    if session.state == State.EXECUTING:
        return False, "an action is running"
    if action != "undo" and action not in ACTIONS_BY_STATE[session.state]:
        return False, f"not possible while {session.state.value}"
    ctx = session._context()
    try:
        if action == "undo":
            last = _last_reversible(session)
            return (True, f"undo {last.action}") if last else (False, "there is nothing to undo")
        if action == "pick":
            obj = _object(session, args.get("id"))
            pick_action.check_graspable(obj, ctx)
            grasp = pick_action.grasp_pose(obj, ctx)
            above = grasp.translated(dz=ctx.params.motion.approach)
            reasons = []
            for side in arms_for(obj.position[1]):
                try:
                    session.motion.sync_scene(session.world)
                    seed = session.motion.ik(side, above, session.sim.joint_state())
                    session.motion.sync_scene(session.world, ignore=(obj.id,))
                    session.motion.ik(side, grasp, {**session.sim.joint_state(), **seed})
                    return True, f"{side} arm"
                except PlanningFailed as e:
                    reasons.append(e.code)
                finally:
                    session.motion.sync_scene(session.world)
            if all(r == "unreachable" for r in reasons):
                return False, f"{obj.name} is out of reach of both arms"
            return False, f"no collision-free grasp of {obj.name} ({', '.join(reasons)})"
        if action in ("place", "stack"):
            _, held, _ = _holding(session)
            if action == "place":
                place_action.check_place_target(ctx, held, _number(args, "x"), _number(args, "y"),
                                                _number(args, "yaw", 0.0))
            return True, ""
        if action in ("push", "use_as_tool"):
            key = "id" if action == "push" else "target_id"
            obj = _object(session, args.get(key))
            if "x" not in args or "y" not in args:
                return True, ""  # the menu entry: the target is not chosen yet
            x, y = _number(args, "x"), _number(args, "y")
            if action == "push":
                _, contact, finish = push_action.push_poses(ctx, obj, x, y)
                sides: tuple[str, ...] = push_action.push_arms(obj, x, y)
            else:
                side, held, t_hand_obj = _holding(session)
                _, contact, finish = push_action.tool_poses(ctx, held, t_hand_obj, obj, x, y)
                sides = (side,)
            return _reachable(session, sides, [contact.translated(dz=ctx.params.motion.approach), finish],
                              f"{obj.name} cannot be pushed to ({x:.2f}, {y:.2f}): out of reach of "
                              + ("both arms" if action == "push" else f"the {sides[0]} arm"))
    except ActionFailed as e:
        return False, e.message
    return False, f"unknown action {action!r}"


def _reachable(session: Session, sides: tuple[str, ...], poses: list[Any], refusal: str) -> tuple[bool, str]:
    """(True, arm) when one of ``sides`` reaches every pose (IK, collisions ignored: the push
    itself touches the object), else (False, refusal)."""
    for side in sides:
        seed = session.sim.joint_state()
        try:
            for pose in poses:
                seed = {**seed, **session.motion.ik(side, pose, seed, check_collision=False)}
        except PlanningFailed:
            continue
        return True, f"{side} arm"
    return False, refusal


def preview(session: Session, action: str, args: dict[str, Any]) -> list[Any]:
    """The first joint-space motion an action would make (planned, not executed)."""
    from sati.engine.arms import arms_for
    from sati.engine.poses import Pose

    ok, reason = feasibility(session, action, args)
    if not ok:
        raise ActionFailed("infeasible", reason)
    ctx = session._context()
    approach = ctx.params.motion.approach
    now = session.sim.joint_state()
    session.motion.sync_scene(session.world)

    def first(sides: tuple[str, ...], goal: Pose, what: str) -> list[Any]:
        for side in sides:
            try:
                return [session.motion.plan_to_pose(side, goal, now)]
            except PlanningFailed:
                continue
        raise ActionFailed("unreachable", f"no motion found {what}")

    if action == "pick":
        obj = _object(session, args.get("id"))
        return first(arms_for(obj.position[1]), pick_action.grasp_pose(obj, ctx).translated(dz=approach),
                     f"above {obj.name}")
    if action == "push":
        obj = _object(session, args.get("id"))
        x, y = _number(args, "x"), _number(args, "y")
        _, contact, _ = push_action.push_poses(ctx, obj, x, y)
        return first(push_action.push_arms(obj, x, y), contact.translated(dz=approach), f"behind {obj.name}")
    side, held, t_hand_obj = _holding(session)
    table_z = session.world.table.height  # type: ignore[union-attr]
    if action == "place":
        z = table_z + held.size[2] / 2 + ctx.params.motion.release_clearance
        goal = Pose.from_xyz_rpy(_number(args, "x"), _number(args, "y"), z, 0, 0, _number(args, "yaw", 0.0))
        return first((side,), (goal * t_hand_obj.inverse()).translated(dz=approach), "above the place target")
    if action == "stack":
        base = _object(session, args.get("on_id"))
        z = base.position[2] + base.size[2] / 2 + held.size[2] / 2 + ctx.params.motion.release_clearance
        yaw = base.yaw + int(args.get("orientation", 0)) * math.pi / 2
        goal = Pose.from_xyz_rpy(base.position[0], base.position[1], z, 0, 0, yaw)
        return first((side,), (goal * t_hand_obj.inverse()).translated(dz=approach), f"above {base.name}")
    if action == "use_as_tool":
        target = _object(session, args.get("target_id"))
        _, contact, _ = push_action.tool_poses(ctx, held, t_hand_obj, target, _number(args, "x"), _number(args, "y"))
        return first((side,), contact.translated(dz=approach), f"behind {target.name}")
    return []
