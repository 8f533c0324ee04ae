"""After a failure or a stop: grippers that closed on nothing registered are opened, and both
arms return to ready (a hand near the table first lifts straight up)."""

from __future__ import annotations

from sati.engine.context import ActionContext
from sati.engine.errors import ActionFailed
from sati.engine.workspace import Workspace

#: A hand lower than this above the table first lifts straight up before planning to ready (m).
ESCAPE_BELOW = 0.25
#: How far that straight lift goes (m).
ESCAPE_LIFT = 0.08
#: A gripper at least this wide (m) is open, not closed on something.
OPEN_WIDTH = 0.075


def release_unregistered(ws: Workspace) -> None:
    """Opens a gripper that closed on something the engine does not count as held (a pick
    stopped while the fingers closed): the object is put down where it is, not carried off."""
    hand = ws.motion.holding()
    for side in ("left", "right"):
        if hand is not None and hand[0] == side:
            continue
        if ws.gripper_holds(side) and ws.robot.gripper_width(side) < OPEN_WIDTH:
            ws.robot.open_gripper(side)
            ws.events.log("info", f"the {side} gripper had closed on something; it was opened")


def return_to_ready(ws: Workspace, ctx: ActionContext) -> None:
    """Both arms to ready: a hand near the table first lifts straight up, then plans to ready."""
    table = ws.world.table
    table_z = table.height if table is not None else 0.75
    for side in ("left", "right"):
        ready = ws.robot.ready_positions(side)
        now = ws.robot.joint_state()
        if max(abs(now[k] - v) for k, v in ready.items()) < 0.01:
            continue
        hand = ctx.hand_pose(side)
        if hand.position[2] < table_z + ESCAPE_BELOW:
            try:
                ctx.move_line(side, [hand.translated(dz=ESCAPE_LIFT)], what="up", collisions=False)
            except ActionFailed:
                pass  # plan to ready from where it is
        ws.motion.sync_scene(ws.world)
        ctx.go_ready(side, leaving_contact=True)  # it may have stopped touching something
