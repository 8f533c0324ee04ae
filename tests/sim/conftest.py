"""Fixtures of the simulation tests: a shared headless simulation and a pybullet IK helper."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pybullet
import pytest

from sati.sim import Simulation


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
