"""The robot in a pybullet client: its URDF, its SRDF named states and name lookups."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
DUAL_PANDA_URDF = ROBOTS_DIR / "dual_panda.urdf"

SIDES = ("left", "right")
#: Strength of the coupling that keeps the two fingers of a hand symmetric (N).
FINGER_COUPLING_FORCE = 50.0


@dataclass(frozen=True)
class JointLimits:
    """Limits of one joint from the URDF: position (rad or m), velocity, effort."""

    lower: float
    upper: float
    velocity: float
    effort: float


def check_side(side: str) -> str:
    """Returns ``side`` if it is ``"left"`` or ``"right"``; raises ValueError otherwise."""
    if side not in SIDES:
        raise ValueError(f"arm side must be 'left' or 'right', got {side!r}")
    return side


class RobotModel:
    """The dual-arm robot loaded into one pybullet client (fixed base at the world origin).

    Joint and link names are the URDF's; ``base_link`` is link index -1. Named states come
    from the SRDF beside the URDF (same stem, ``.srdf``).
    """

    def __init__(
        self, client: int, urdf: Path = DUAL_PANDA_URDF, *, self_collision: bool = True
    ) -> None:
        """Loads ``urdf`` with a fixed base.

        Args:
            client: pybullet client id.
            urdf: the robot; its SRDF must sit beside it.
            self_collision: True makes links of *different* parts (each arm with its gripper,
                the torso with the head) collide with each other, except the SRDF's disabled
                pairs; links within one arm never collide (the planner keeps them apart and
                their meshes overlap at the joints).

        Raises:
            FileNotFoundError: the URDF or its SRDF is missing.
        """
        self.client = client
        self.urdf = Path(urdf)
        self.srdf = self.urdf.with_suffix(".srdf")
        if not self.urdf.exists() or not self.srdf.exists():
            raise FileNotFoundError(f"robot description {self.urdf} or {self.srdf} is missing")
        flags = pybullet.URDF_USE_INERTIA_FROM_FILE
        if self_collision:
            flags |= pybullet.URDF_USE_SELF_COLLISION
        self.body_id = pybullet.loadURDF(
            str(self.urdf), useFixedBase=True, physicsClientId=client, flags=flags
        )
        self._joint_index: dict[str, int] = {}
        self._link_index: dict[str, int] = {"base_link": -1}
        self._limits: dict[str, JointLimits] = {}
        movable = []
        for j in range(pybullet.getNumJoints(self.body_id, physicsClientId=client)):
            info = pybullet.getJointInfo(self.body_id, j, physicsClientId=client)
            name, link = info[1].decode(), info[12].decode()
            self._joint_index[name] = j
            self._link_index[link] = j
            if info[2] != pybullet.JOINT_FIXED:
                movable.append(name)
                self._limits[name] = JointLimits(info[8], info[9], info[11], info[10])
        self.movable_joints: tuple[str, ...] = tuple(movable)
        self._states = _read_group_states(self.srdf)
        if self_collision:
            self._filter_self_collision()
        for side in ("left", "right"):
            self._couple_fingers(side)
            self._drop_friction_anchors(side)

    def _couple_fingers(self, side: str) -> None:
        """Couples ``side``'s two fingers like the Franka Hand's rack: they move together and
        stay symmetric, so closing centres the object between them (as on the real hand); two
        independent fingers would leave it wherever the first finger pushed it."""
        a, b = (self.joint_index(j) for j in self.finger_joints(side))
        cid = pybullet.createConstraint(
            self.body_id, a, self.body_id, b, pybullet.JOINT_GEAR, (1, 0, 0), (0, 0, 0), (0, 0, 0),
            physicsClientId=self.client,
        )  # fmt: skip
        pybullet.changeConstraint(cid, gearRatio=-1, erp=0.1, maxForce=FINGER_COUPLING_FORCE,
                                  physicsClientId=self.client)  # fmt: skip

    def _drop_friction_anchors(self, side: str) -> None:
        """Switches off the ``<friction_anchor/>`` the stock Panda URDF gives the fingers.

        With an anchor, Bullet keeps a finger's cached contact point (and the normal it had when
        it was found) for as long as the friction stays inside the cone, instead of replacing it
        by the point found now. Squeezing an object that sits slightly turned between the pads
        leaves such points on the pad edges with normals that point *into* the closing
        direction; opening then deepens them along their stale normal, so their contact force
        grows and the fingers jam a few millimetres open (3.8 cm of 8 cm). The grasp is held by
        a constraint (:class:`~sati.sim.gripper.Attachments`), so the anchor buys nothing here.
        """
        for finger in self.finger_links(side):
            pybullet.changeDynamics(self.body_id, self.link_index(finger), frictionAnchor=0,
                                    physicsClientId=self.client)  # fmt: skip

    def _filter_self_collision(self) -> None:
        def part(link: str) -> str:
            return link.split("_", 1)[0] if link.startswith(("left_", "right_")) else "torso"

        disabled = _read_disabled_pairs(self.srdf)
        links = list(self._link_index)
        for i, a in enumerate(links):
            for b in links[i + 1 :]:
                if part(a) == part(b) or frozenset((a, b)) in disabled:
                    pybullet.setCollisionFilterPair(
                        self.body_id, self.body_id, self._link_index[a], self._link_index[b],
                        enableCollision=0, physicsClientId=self.client,
                    )  # fmt: skip

    # -- names -----------------------------------------------------------------------------

    def joint_index(self, name: str) -> int:
        """pybullet index of a joint; raises KeyError naming the joint."""
        try:
            return self._joint_index[name]
        except KeyError:
            raise KeyError(f"robot has no joint {name!r}") from None

    def link_index(self, name: str) -> int:
        """pybullet index of a link (-1 for ``base_link``); raises KeyError naming it."""
        try:
            return self._link_index[name]
        except KeyError:
            raise KeyError(f"robot has no link {name!r}") from None

    def limits(self, joint: str) -> JointLimits:
        """URDF limits of a movable joint; raises KeyError for a fixed or unknown joint."""
        try:
            return self._limits[joint]
        except KeyError:
            raise KeyError(f"robot has no movable joint {joint!r}") from None

    @staticmethod
    def arm_joints(side: str) -> tuple[str, ...]:
        """The 7 arm joints of ``side`` ("left" or "right"), base to wrist."""
        return tuple(f"{check_side(side)}_panda_joint{i}" for i in range(1, 8))

    @staticmethod
    def finger_joints(side: str) -> tuple[str, str]:
        """The two prismatic finger joints of ``side`` (0..0.04 m each)."""
        s = check_side(side)
        return f"{s}_panda_finger_joint1", f"{s}_panda_finger_joint2"

    @staticmethod
    def finger_links(side: str) -> tuple[str, str]:
        """The two finger links of ``side``."""
        s = check_side(side)
        return f"{s}_panda_leftfinger", f"{s}_panda_rightfinger"

    @staticmethod
    def hand_link(side: str) -> str:
        """The hand link (carries the fingers) of ``side``."""
        return f"{check_side(side)}_panda_hand"

    @staticmethod
    def tool_frame(side: str) -> str:
        """The tool frame between the fingertips of ``side`` (``left_hand``/``right_hand``)."""
        return f"{check_side(side)}_hand"

    # -- state -----------------------------------------------------------------------------

    def named_state(self, name: str, group: str) -> dict[str, float]:
        """Joint values of the SRDF ``group_state`` ``name`` of ``group``.

        Raises:
            KeyError: no such state, naming the states there are.
        """
        try:
            return dict(self._states[(group, name)])
        except KeyError:
            known = ", ".join(f"{g}/{n}" for g, n in sorted(self._states))
            raise KeyError(f"SRDF has no state {name!r} for group {group!r} ({known})") from None

    def positions(self, joints: tuple[str, ...] | list[str]) -> np.ndarray:
        """Measured positions of ``joints`` (rad or m)."""
        idx = [self.joint_index(j) for j in joints]
        states = pybullet.getJointStates(self.body_id, idx, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def velocities(self, joints: tuple[str, ...] | list[str]) -> np.ndarray:
        """Measured velocities of ``joints`` (rad/s or m/s)."""
        idx = [self.joint_index(j) for j in joints]
        states = pybullet.getJointStates(self.body_id, idx, physicsClientId=self.client)
        return np.array([s[1] for s in states])

    def reset_positions(self, values: dict[str, float]) -> None:
        """Teleports joints to ``values`` with zero velocity (no physics in between)."""
        for joint, value in values.items():
            pybullet.resetJointState(
                self.body_id, self.joint_index(joint), float(value), 0.0,
                physicsClientId=self.client,
            )  # fmt: skip

    def link_pose(self, link: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """World pose of a link's URDF frame: (position (m), quaternion (x, y, z, w))."""
        index = self.link_index(link)
        if index < 0:
            pos, orn = pybullet.getBasePositionAndOrientation(
                self.body_id, physicsClientId=self.client
            )
            return tuple(pos), tuple(orn)
        state = pybullet.getLinkState(
            self.body_id, index, computeForwardKinematics=True, physicsClientId=self.client
        )
        return tuple(state[4]), tuple(state[5])


def _read_disabled_pairs(srdf: Path) -> set[frozenset[str]]:
    """The SRDF's ``disable_collisions`` pairs."""
    root = ET.parse(srdf).getroot()
    return {frozenset((p.get("link1"), p.get("link2"))) for p in root.iter("disable_collisions")}


def _read_group_states(srdf: Path) -> dict[tuple[str, str], dict[str, float]]:
    """(group, state name) -> joint values, from an SRDF's ``group_state`` elements."""
    root = ET.parse(srdf).getroot()
    states = {}
    for el in root.findall("group_state"):
        values = {j.get("name"): float(j.get("value")) for j in el.findall("joint")}
        states[(el.get("group"), el.get("name"))] = values
    return states
