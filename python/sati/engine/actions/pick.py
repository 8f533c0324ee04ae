"""pick(object): over the object's top, down, close the fingers, lift, back to ready."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from sati.engine.actions.base import Action, ArgField, Outcome, first_motion
from sati.engine.actions.grasping import check_graspable, grasp_pose, pick, place
from sati.engine.arms import arms_for
from sati.engine.context import ActionContext
from sati.engine.motion import PlanningFailed
from sati.engine.types import State
from sati.engine.verification import Held

if TYPE_CHECKING:
    from sati.engine.history import HistoryEntry, Snapshot
    from sati.engine.workspace import Workspace

@dataclass(frozen=True)
class PickArgs:
    id: str  #: the object to pick


class Pick(Action):
    """Pick an object up (ready -> tooled)."""

    name = "pick"
    label = "Pick"
    states = (State.READY,)
    fields = (ArgField("id", "id", doc="the object to pick"),)
    Args = PickArgs
    needs_object = "id"

    def check(self, ws: Workspace, args: PickArgs) -> None:
        ws.object(args.id)

    def feasibility(self, ws: Workspace, ctx: ActionContext, args: PickArgs) -> tuple[bool, str]:
        obj = ws.object(args.id)
        check_graspable(obj, ctx)
        grasp = grasp_pose(obj, ctx)
        above = grasp.translated(dz=ctx.params.motion.approach)
        reasons = []
        for side in arms_for(obj.position[1]):
            try:
                ws.motion.sync_scene(ws.world)
                seed = ws.motion.ik(side, above, ws.robot.joint_state())
                ws.motion.sync_scene(ws.world, ignore=(obj.id,))
                ws.motion.ik(side, grasp, {**ws.robot.joint_state(), **seed})
                return True, f"{side} arm"
            except PlanningFailed as e:
                reasons.append(e.code)
            finally:
                ws.motion.sync_scene(ws.world)
        if all(r == "unreachable" for r in reasons):
            return False, f"{obj.name} is out of reach of both arms"
        ctx.log("debug", f"no grasp of {obj.id}: {', '.join(reasons)}")
        return False, f"{obj.name} cannot be grasped without the hand hitting something"

    def preview(self, ws: Workspace, ctx: ActionContext, args: PickArgs) -> list[Any]:
        obj = ws.object(args.id)
        goal = grasp_pose(obj, ctx).translated(dz=ctx.params.motion.approach)
        return first_motion(ws, arms_for(obj.position[1]), goal, f"above {obj.name}")

    def perform(self, ws: Workspace, ctx: ActionContext, args: PickArgs, before: Snapshot) -> Outcome:
        obj = ws.object(args.id)
        side, t_hand_obj, tilt = pick(ctx, obj)
        others = frozenset(o.id for o in before.objects if o.id != obj.id)
        return Outcome(State.TOOLED, side, obj, Held(obj, side, others, tilt), t_hand_obj)

    def inverse(self, entry: HistoryEntry) -> tuple[str, dict[str, Any]] | None:
        was = entry.subject_before
        return None if was is None else ("place", {"x": was.position[0], "y": was.position[1], "yaw": was.yaw})

    def revert(self, ws: Workspace, ctx: ActionContext, args: PickArgs, before: Snapshot) -> None:
        hand = ws.motion.holding()
        if hand is None or not ws.gripper_holds(hand[0]):
            return
        obj = next((o for o in before.objects if o.id == hand[1].id), hand[1])
        place(ctx, hand[0], hand[1], hand[2], obj.position[0], obj.position[1], obj.yaw)
