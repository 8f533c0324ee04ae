"""Fixtures of the simulation tests: a shared headless simulation, a pybullet IK helper and
the real core's IK as the judge of reach."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pybullet
import pytest

from sati.sim import DUAL_PANDA_URDF, Simulation


@pytest.fixture(scope="module")
def sim() -> Iterator[Simulation]:
    """One headless default-scene simulation per test module; tests reset() it as needed."""
    with Simulation("default", seed=0, headless=True) as s:
        yield s


@pytest.fixture(scope="session")
def ik():
    """The :func:`top_down_ik` helper, as a fixture (tests cannot import conftest)."""
    return top_down_ik


def top_down_ik(sim: Simulation, side: str, position, yaw: float = 0.0) -> dict[str, float]:
    """Arm joints that put ``side``'s tool frame at ``position`` (world, m), pointing down,
    fingers closing across ``yaw`` (rad) — pybullet's own IK, seeded at the current state."""
    rb = sim.robot
    names = rb.movable_joints
    lo = [rb.limits(j).lower for j in names]
    hi = [rb.limits(j).upper for j in names]
    solution = pybullet.calculateInverseKinematics(
        rb.body_id,
        rb.link_index(rb.tool_frame(side)),
        list(position),
        pybullet.getQuaternionFromEuler([math.pi, 0.0, yaw]),
        lowerLimits=lo,
        upperLimits=hi,
        jointRanges=[h - low for h, low in zip(hi, lo)],
        restPoses=list(sim.joint_positions(names)),
        maxNumIterations=500,
        residualThreshold=1e-5,
        physicsClientId=sim.client,
    )
    by_name = dict(zip(names, solution))
    return {j: by_name[j] for j in rb.arm_joints(side)}


@pytest.fixture(scope="module")
def reaching_arm(core):
    """``reaching_arm(sim, name)``: the arm (``"left"``/``"right"``) whose real core IK finds a
    collision-free top-down grasp of the object (fingertips at the engine's grasp depth,
    closing along one of its grasp directions, fingers open) and the pose 10 cm above it, with
    the table and every other object in the core's scene; None when no arm does."""
    from sati.sim.grasp_clearance import grasp_directions

    moving = {j["name"] for j in core.load_robot(str(DUAL_PANDA_URDF))["joints"]}

    def arm_for(sim: Simulation, name: str) -> str | None:
        t = sim.scene.table
        boxes = [{"id": "table", "size": [t.size[0], t.size[1], 0.05],
                  "position": [t.center_xy[0], t.center_xy[1], t.top_z - 0.025]}]  # fmt: skip
        for other in sim.object_names():
            if other != name:
                pos, orn = sim.object_pose(other)
                boxes.append({"id": other, "size": list(sim.object_info(other).size),
                              "position": list(pos), "orientation": list(orn)})  # fmt: skip
        core.set_scene(clear=True, padding=0.0, objects=boxes)  # the true geometry
        (x, y, z), orn = sim.object_pose(name)
        height = sim.object_info(name).size[2]
        tip = z + height / 2 - max(0.012, min(0.02, height / 2, height - 0.022))
        yaw = pybullet.getEulerFromQuaternion(orn)[2]
        state = dict(sim.ready_positions())
        for side in ("left", "right"):
            # Open fingers; the core knows only the driving joint (the other mimics it).
            state.update({j: 0.04 for j in sim.robot.finger_joints(side) if j in moving})
        for side in ("left", "right"):
            for direction in grasp_directions(sim.scene.object(name), yaw):
                for flip in (0.0, math.pi):
                    # Euler (pi, 0, a) closes the fingers along world yaw a + pi/2.
                    q = pybullet.getQuaternionFromEuler([math.pi, 0.0, direction - math.pi / 2 + flip])
                    if _ik_ok(core, side, (x, y, tip), q, state) and _ik_ok(
                        core, side, (x, y, tip + 0.10), q, state
                    ):
                        return side
        return None

    return arm_for


def _ik_ok(core, side: str, position, orientation, state) -> bool:
    from sati.errors import CoreError

    try:
        core.ik(f"{side}_arm", list(position), list(orientation), link=f"{side}_hand",
                state=state, timeout=0.2, check_collision=True)  # fmt: skip
    except CoreError as err:
        if err.code in ("unreachable", "goal_in_collision"):
            return False
        raise
    return True
