"""Finger contact and grasp attachment: an object is held only while both fingers touch it.

Friction alone holds a box between the Panda's convex fingers poorly in pybullet, so once
*both* fingers touch the same object after closing, a fixed constraint joins it to the hand
(never before contact); opening the gripper removes it first.
"""

from __future__ import annotations

from dataclasses import dataclass

import pybullet

from sati.sim.robot import RobotModel

#: pybullet's collision group and mask of a moving link loaded from a URDF (Bullet's
#: ``DefaultFilter`` and ``AllFilter``); the fingers keep them.
DYNAMIC_GROUP, ALL_MASK = 1, -1


@dataclass(frozen=True)
class GripperParams:
    """Settings of the two-finger grippers.

    Attributes:
        open_width: distance between the fingers when open (m); 0.08 is the Panda's maximum.
        force: closing force of each finger (N); the URDF's effort limit is 20.
        speed: finger speed (m/s per finger); the URDF's velocity limit is 0.2.
        touch_distance: a finger touches an object when their surfaces are this close (m).
        stall_velocity: the fingers have stopped when both move slower than this (m/s).
        timeout: longest time a gripper motion takes before it is given up (s, simulated).
        attach_max_force: strength of the grasp constraint (N).
    """

    open_width: float = 0.08
    force: float = 20.0
    speed: float = 0.1
    touch_distance: float = 0.001
    stall_velocity: float = 0.002
    timeout: float = 2.0
    attach_max_force: float = 200.0


@dataclass(frozen=True)
class GripperResult:
    """Outcome of opening or closing a gripper.

    Attributes:
        status: ``"holding"`` (closed, both fingers on one object, attached), ``"empty"``
            (closed on nothing or on one finger only), ``"open"`` or ``"interrupted"``.
        held: name of the held object, or None.
        width: distance between the fingers at the end (m).
        touching: names of the objects each finger (left, right) touches at the end.
    """

    status: str
    held: str | None
    width: float
    touching: tuple[tuple[str, ...], tuple[str, ...]]


class Attachments:
    """Which object each hand holds, and the pybullet constraints that hold them."""

    def __init__(self, robot: RobotModel, params: GripperParams) -> None:
        self._robot = robot
        self._params = params
        self._held: dict[str, tuple[str, int, int]] = {}  # side -> (name, body, constraint)

    def touching(self, side: str, bodies: dict[str, int]) -> tuple[tuple[str, ...], ...]:
        """Names of the objects within ``touch_distance`` of each finger (left, right)."""
        robot = self._robot
        out = []
        for finger in robot.finger_links(side):
            link = robot.link_index(finger)
            near = []
            for name, body in bodies.items():
                pts = pybullet.getClosestPoints(
                    robot.body_id, body, self._params.touch_distance, linkIndexA=link,
                    physicsClientId=robot.client,
                )  # fmt: skip
                if pts:
                    near.append(name)
            out.append(tuple(near))
        return tuple(out)

    def held(self, side: str) -> str | None:
        """Name of the object attached to ``side``'s hand, or None."""
        entry = self._held.get(side)
        return entry[0] if entry else None

    def side_holding(self, name: str) -> str | None:
        """The side whose hand has ``name`` attached, or None."""
        for side, (held, _, _) in self._held.items():
            if held == name:
                return side
        return None

    def attach(self, side: str, name: str, body: int) -> None:
        """Fixes ``body`` to ``side``'s hand where it is now."""
        robot, client = self._robot, self._robot.client
        hand = robot.link_index(robot.hand_link(side))
        # Constraint frames are relative to the link's centre of mass (getLinkState [0], [1]).
        hand_state = pybullet.getLinkState(
            robot.body_id, hand, computeForwardKinematics=True, physicsClientId=client
        )
        obj_pos, obj_orn = pybullet.getBasePositionAndOrientation(body, physicsClientId=client)
        inv_pos, inv_orn = pybullet.invertTransform(hand_state[0], hand_state[1])
        rel_pos, rel_orn = pybullet.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
        cid = pybullet.createConstraint(
            robot.body_id, hand, body, -1, pybullet.JOINT_FIXED, (0, 0, 0),
            parentFramePosition=rel_pos, childFramePosition=(0, 0, 0),
            parentFrameOrientation=rel_orn, childFrameOrientation=(0, 0, 0, 1),
            physicsClientId=client,
        )  # fmt: skip
        pybullet.changeConstraint(cid, maxForce=self._params.attach_max_force,
                                  physicsClientId=client)  # fmt: skip
        self._held[side] = (name, body, cid)

    def detach(self, side: str) -> str | None:
        """Removes ``side``'s grasp constraint; returns the name it held, or None."""
        entry = self._held.pop(side, None)
        if entry is None:
            return None
        pybullet.removeConstraint(entry[2], physicsClientId=self._robot.client)
        return entry[0]

    def forget_contacts(self, side: str) -> None:
        """Drops the contact points pybullet has cached for ``side``'s fingers.

        Bullet refreshes a cached point's depth along the normal it had when it was found and
        drops it only once it separates or slides 2 cm; a point whose old normal points into the
        closing direction deepens as the fingers open and never goes. Re-adding a finger's
        collider to the world (same group and mask) clears its cache; the next step finds the
        contacts as they are now, so a release is not held by what the grasp left behind.
        """
        robot = self._robot
        for finger in robot.finger_links(side):
            pybullet.setCollisionFilterGroupMask(
                robot.body_id, robot.link_index(finger), DYNAMIC_GROUP, ALL_MASK,
                physicsClientId=robot.client,
            )  # fmt: skip

    def detach_all(self) -> None:
        """Removes every grasp constraint."""
        for side in list(self._held):
            self.detach(side)
