"""The paper's recovery from planning failures: disturbed goals, bounded attempts, no motion."""

from __future__ import annotations

import math

import pytest

from sati.engine import Session
from sati.engine.errors import ActionFailed
from sati.engine.poses import Pose


def test_a_goal_in_collision_is_retried_with_disturbances_then_refused(ready: Session) -> None:
    ctx = ready._context()
    logs = []
    ctx.log = lambda level, message: logs.append(message)
    ready.motion.sync_scene(ready.world)
    table_z = ready.world.table.height
    inside_table = Pose.from_xyz_rpy(0.55, 0.15, table_z - 0.02, math.pi, 0, 0)
    joints = ready.joint_state()
    with pytest.raises(ActionFailed) as failure:
        ctx.move_to("left", inside_table, what="into the table")
    assert failure.value.code in ("goal_in_collision", "timeout")
    assert ctx.attempts == ready.params.retry.attempts
    assert sum("retrying with a disturbance" in m for m in logs) == ready.params.retry.attempts
    assert "cannot move the left hand into the table" in failure.value.message
    assert max(abs(joints[k] - v) for k, v in ready.joint_state().items()) < 1e-3, "nothing may move"


def test_a_pose_beyond_reach_is_not_retried(ready: Session) -> None:
    ctx = ready._context()
    far = Pose.from_xyz_rpy(1.6, 0.0, 0.9, math.pi, 0, 0)
    with pytest.raises(ActionFailed) as failure:
        ctx.move_to("left", far, what="to the far wall")
    assert failure.value.code == "unreachable"
    assert ctx.attempts == 1
    assert "reach" in failure.value.message
