"""Grasping with the real fingers: held only after both fingers touch, lifted with the hand."""

from __future__ import annotations

import math

import numpy as np
import pybullet

from sati.sim import Simulation

#: Constraints that are always there: the finger coupling of each hand (no grasp).
FINGER_COUPLINGS = 2

def _yaw(sim: Simulation, name: str) -> float:
    return pybullet.getEulerFromQuaternion(sim.object_pose(name)[1])[2]


def _descend_onto(sim: Simulation, ik, side: str, name: str, *, offset=(0.0, 0.0)) -> None:
    """Above the object, then down so the fingertips are level with its centre."""
    (x, y, z), _ = sim.object_pose(name)
    x, y = x + offset[0], y + offset[1]
    yaw = _yaw(sim, name)
    assert sim.move_joints(ik(sim, side, (x, y, z + 0.15), yaw), max_velocity=1.0).ok
    assert sim.move_joints(ik(sim, side, (x, y, z + 0.005), yaw), max_velocity=0.3).ok


def test_scripted_grasp_holds_only_after_both_fingers_touch_and_lifts(sim: Simulation, ik):
    sim.reset()
    side, name = "left", "red_box"
    start, _ = sim.object_pose(name)
    _descend_onto(sim, ik, side, name)
    assert not sim.is_held(name), "not held before the fingers close"
    assert pybullet.getNumConstraints(physicsClientId=sim.client) == FINGER_COUPLINGS

    result = sim.close_gripper(side)

    assert result.status == "holding" and result.held == name
    assert name in result.touching[0] and name in result.touching[1]
    assert abs(result.width - sim.object_info(name).size[0]) < 0.01  # m: fingers on the box
    assert sim.is_held(name) and sim.held_object(side) == name
    lift = ik(sim, side, (start[0], start[1], start[2] + 0.20), _yaw(sim, name))
    assert sim.move_joints(lift, max_velocity=0.5).ok
    lifted, _ = sim.object_pose(name)
    assert lifted[2] - start[2] > 0.15, "the object rose with the hand"
    assert sim.is_held(name)

    release = sim.open_gripper(side)

    assert release.status == "open" and release.width > 0.075
    assert not sim.is_held(name) and sim.held_object(side) is None
    assert pybullet.getNumConstraints(physicsClientId=sim.client) == FINGER_COUPLINGS
    sim.step(240)
    dropped, _ = sim.object_pose(name)
    assert dropped[2] < start[2] + 0.01, "released, the object fell back to the table"


def test_closing_beside_an_object_holds_nothing(sim: Simulation, ik):
    sim.reset()
    side, name = "right", "blue_box"
    start, _ = sim.object_pose(name)
    # 8 cm beside the box, across the fingers' closing direction: they close on air.
    yaw = _yaw(sim, name)
    offset = (0.08 * math.cos(yaw), 0.08 * math.sin(yaw))
    _descend_onto(sim, ik, side, name, offset=offset)

    result = sim.close_gripper(side)

    assert result.status == "empty" and result.held is None
    assert result.width < 0.005
    assert pybullet.getNumConstraints(physicsClientId=sim.client) == FINGER_COUPLINGS
    assert not sim.is_held(name)
    up = ik(sim, side, (start[0] + offset[0], start[1] + offset[1], start[2] + 0.2), yaw)
    assert sim.move_joints(up).ok
    np.testing.assert_allclose(sim.object_pose(name)[0], start, atol=0.01)


def test_closing_centres_an_off_centre_object_between_the_fingers(sim: Simulation, ik):
    """The fingers are coupled like the Franka Hand's: an object 1 cm off the middle of the open
    fingers ends centred between them, so the engine's idea of where it sits in the hand holds."""
    sim.reset()
    side, name = "left", "red_box"
    (x, y, z), orientation = sim.object_pose(name)
    yaw = _yaw(sim, name)
    assert sim.move_joints(ik(sim, side, (x, y, z + 0.15), yaw), max_velocity=1.0).ok
    fingers = [np.array(sim.link_pose(link)[0][:2]) for link in sim.robot.finger_links(side)]
    across = (fingers[0] - fingers[1]) / np.linalg.norm(fingers[0] - fingers[1])  # the closing direction
    sim.set_object_pose(name, (x + 0.01 * across[0], y + 0.01 * across[1], z), orientation)
    # Heavy and grippy: the first finger to touch can barely shove it (as with a long stick).
    pybullet.changeDynamics(sim.world.body(name), -1, mass=1.5, lateralFriction=1.0, physicsClientId=sim.client)
    assert sim.move_joints(ik(sim, side, (x, y, z + 0.005), yaw), max_velocity=0.3).ok

    assert sim.close_gripper(side).status == "holding"

    left, right = sim.robot.positions(sim.robot.finger_joints(side))
    assert abs(left - right) < 0.002, (left, right)
    middle = sum(np.array(sim.link_pose(link)[0][:2]) for link in sim.robot.finger_links(side)) / 2
    box = np.array(sim.object_pose(name)[0][:2])
    assert abs(float((box - middle) @ across)) < 0.003, "the box is centred between the fingers"
