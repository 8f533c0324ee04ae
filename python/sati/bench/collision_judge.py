"""An independent collision judge for planning: pybullet (DIRECT) on the same URDF.

It shares nothing with the core's FCL code: pybullet parses the URDF itself, builds its own
convex hulls of the collision meshes and answers getClosestPoints. Self-collision pairs it
skips are only those the robot's authors declared (SRDF ``disable_collisions``) and links
joined directly (through geometry-less frames), never the core's sampled ones.
"""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pybullet as p


class PybulletJudge:
    """Checks robot states for collisions with pybullet.

    Args:
        urdf: the robot's URDF.
        srdf: its SRDF; its ``disable_collisions`` pairs are not checked.
        skip_pairs: further link-name pairs not checked (links in contact by design).
    """

    def __init__(self, urdf: Path, srdf: Path | None = None, *,
                 skip_pairs: Iterable[tuple[str, str]] = ()) -> None:
        self.client = p.connect(p.DIRECT)
        self.robot = p.loadURDF(str(urdf), useFixedBase=True, physicsClientId=self.client)
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {p.getBodyInfo(self.robot, physicsClientId=self.client)[0].decode(): -1}
        parent: dict[int, int] = {}
        for i in range(p.getNumJoints(self.robot, physicsClientId=self.client)):
            info = p.getJointInfo(self.robot, i, physicsClientId=self.client)
            self.joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
            parent[i] = info[16]
        self.link_name = {v: k for k, v in self.link_index.items()}
        has_shape = {i: bool(p.getCollisionShapeData(self.robot, i, physicsClientId=self.client))
                     for i in self.link_index.values()}
        skip: set[frozenset[int]] = set()
        for child, par in parent.items():  # adjacent, looking through geometry-less links
            skip.add(frozenset((child, par)))
            while par != -1 and not has_shape[par]:
                par = parent[par]
                skip.add(frozenset((child, par)))
        if srdf is not None:
            for e in ET.parse(srdf).getroot().iter("disable_collisions"):
                a, b = e.get("link1"), e.get("link2")
                if a in self.link_index and b in self.link_index:
                    skip.add(frozenset((self.link_index[a], self.link_index[b])))
        for a, b in skip_pairs:  # e.g. pairs in contact at every state (MoveIt's "Default")
            if a in self.link_index and b in self.link_index:
                skip.add(frozenset((self.link_index[a], self.link_index[b])))
        links = [i for i in self.link_index.values() if has_shape[i]]
        self.self_pairs = [(a, b) for k, a in enumerate(links) for b in links[k + 1:]
                           if frozenset((a, b)) not in skip]
        self.boxes: dict[str, int] = {}

    def close(self) -> None:
        p.disconnect(self.client)

    def set_boxes(self, boxes: Iterable[Mapping]) -> None:
        """Replaces the world objects, in the core's object form (unpadded): ``{"id",
        ["shape"], "size" | "radius" [+ "length"], "position", "orientation"}``."""
        for body in self.boxes.values():
            p.removeBody(body, physicsClientId=self.client)
        self.boxes = {}
        for b in boxes:
            self.boxes[b["id"]] = self.add_shape(b)

    def add_shape(self, obj: Mapping) -> int:
        """A static body for one object in the core's form (box, cylinder, sphere, capsule,
        convex_mesh or mesh with inline vertices)."""
        kind = obj.get("shape", "box")
        position, orientation = obj["position"], obj.get("orientation", (0, 0, 0, 1))
        if kind == "box":
            return self.add_box(obj["size"], position, orientation)
        c = self.client
        if kind == "sphere":
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=obj["radius"], physicsClientId=c)
        elif kind == "cylinder":
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=obj["radius"], height=obj["length"],
                                           physicsClientId=c)
        elif kind == "capsule":
            shape = p.createCollisionShape(p.GEOM_CAPSULE, radius=obj["radius"], height=obj["length"],
                                           physicsClientId=c)
        elif kind == "convex_mesh":  # pybullet makes its own convex hull of the vertices
            shape = p.createCollisionShape(p.GEOM_MESH, vertices=np.asarray(obj["vertices"], dtype=float).tolist(),
                                           physicsClientId=c)
        elif kind == "mesh":  # a static concave triangle mesh
            shape = p.createCollisionShape(p.GEOM_MESH, vertices=np.asarray(obj["vertices"], dtype=float).tolist(),
                                           indices=[int(i) for i in np.asarray(obj["triangles"]).reshape(-1)],
                                           flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=c)
        else:
            raise ValueError(f"object '{obj.get('id')}': unknown shape '{kind}'")
        return p.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, basePosition=list(position),
                                 baseOrientation=list(orientation), physicsClientId=c)

    def add_box(self, size, position, orientation=(0, 0, 0, 1)) -> int:
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[s / 2 for s in size], physicsClientId=self.client)
        return p.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, basePosition=list(position),
                                 baseOrientation=list(orientation), physicsClientId=self.client)

    def set_state(self, names: Iterable[str], values: Iterable[float]) -> None:
        for name, value in zip(names, values):
            p.resetJointState(self.robot, self.joint_index[name], float(value), physicsClientId=self.client)

    def link_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """World position and quaternion (x, y, z, w) of a link frame at the current state."""
        s = p.getLinkState(self.robot, self.link_index[link], computeForwardKinematics=True,
                           physicsClientId=self.client)
        return np.array(s[4]), np.array(s[5])

    def world_distance(self, bodies: Iterable[int] | None = None, *, margin: float = 0.05) -> float:
        """Smallest signed distance (m) between the robot and the boxes; margin if none closer."""
        best = margin
        for box in (self.boxes.values() if bodies is None else bodies):
            for c in p.getClosestPoints(self.robot, box, margin, physicsClientId=self.client):
                best = min(best, c[8])
        return best

    def self_distance(self, *, margin: float = 0.05,
                      moving_prefix: str = "") -> tuple[float, tuple[str, str] | None]:
        """Smallest signed distance (m) over the checked self pairs, and that pair.

        Args:
            moving_prefix: only pairs with a link whose name starts with it (the links that
                move while one arm moves), to save time; "" checks every pair.
        """
        best, pair = margin, None
        for a, b in self.self_pairs:
            if moving_prefix and not (self.link_name[a].startswith(moving_prefix)
                                      or self.link_name[b].startswith(moving_prefix)):
                continue
            for c in p.getClosestPoints(self.robot, self.robot, margin, linkIndexA=a, linkIndexB=b,
                                        physicsClientId=self.client):
                if c[8] < best:
                    best, pair = c[8], (self.link_name[a], self.link_name[b])
        return best, pair

    def body_distance(self, body: int, others: Iterable[int], *, margin: float = 0.05) -> float:
        """Smallest signed distance between one body and others (m)."""
        best = margin
        for o in others:
            for c in p.getClosestPoints(body, o, margin, physicsClientId=self.client):
                best = min(best, c[8])
        return best

    def move_body(self, body: int, position, orientation) -> None:
        p.resetBasePositionAndOrientation(body, list(position), list(orientation), physicsClientId=self.client)

    def robot_distance(self, body: int, *, skip_links: Iterable[str] = (), margin: float = 0.05) -> float:
        """Smallest signed distance between a body and the robot's links except skip_links."""
        skip = {self.link_index[s] for s in skip_links}
        best = margin
        for c in p.getClosestPoints(body, self.robot, margin, physicsClientId=self.client):
            if c[4] not in skip:
                best = min(best, c[8])
        return best

    def path_clearance(self, joint_names: Iterable[str], states: np.ndarray, *,
                       moving_prefix: str = "") -> tuple[float, float]:
        """Smallest world and self distance (m) over a sequence of states (rows of joint values
        in joint_names order); other joints keep their current value."""
        names = list(joint_names)
        world = self_ = float("inf")
        for q in states:
            self.set_state(names, q)
            world = min(world, self.world_distance())
            self_ = min(self_, self.self_distance(moving_prefix=moving_prefix)[0])
        return world, self_


def densify(states: np.ndarray, max_step: float) -> np.ndarray:
    """Rows of states with extra rows linearly inserted so that consecutive rows are at most
    max_step apart (Euclidean, rad)."""
    states = np.asarray(states, dtype=float)
    out = [states[:1]]
    for a, b in itertools.pairwise(states):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / max_step)))
        out.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
    return np.concatenate(out)
