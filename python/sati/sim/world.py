"""The static world and the objects of a scene as pybullet bodies, with their ground truth."""

from __future__ import annotations

from dataclasses import dataclass

import pybullet

from sati.sim.placement import Placement
from sati.sim.scene import ObjectSpec, SceneSpec

#: Colour of the floor (RGBA).
FLOOR_COLOUR = (0.80, 0.80, 0.78, 1.0)
#: Half size of the square floor (m).
FLOOR_HALF_SIZE = 3.0
#: Torsional friction of the objects (m): stops a resting object from spinning in place.
SPINNING_FRICTION = 0.002
#: Rolling friction of the objects (m). With the solver's early exit (``solver_residual``)
#: a resting long box otherwise creeps ~0.7 mm/s; 0.005 keeps every object of 25 random
#: scenes below 0.2 mm/s.
ROLLING_FRICTION = 0.005


@dataclass(frozen=True)
class ObjectInfo:
    """Ground truth about an object, for tests and the renderer only.

    Attributes:
        name: the scene's id.
        shape: ``"box"`` or ``"cylinder"``.
        size: (sx, sy, sz) of a box, (diameter, diameter, height) of a cylinder (m).
        colour: RGBA in [0, 1].
        mass: kg.
    """

    name: str
    shape: str
    size: tuple[float, float, float]
    colour: tuple[float, float, float, float]
    mass: float


class World:
    """Floor, table and the scene's objects in one pybullet client."""

    def __init__(self, client: int, scene: SceneSpec) -> None:
        self.client = client
        self.scene = scene
        self.floor_id = self._static_box(
            (0.0, 0.0, -0.005), (FLOOR_HALF_SIZE, FLOOR_HALF_SIZE, 0.005), FLOOR_COLOUR, 0.8
        )
        t = scene.table
        half = (t.size[0] / 2, t.size[1] / 2, t.top_z / 2)
        self.table_id = self._static_box(
            (t.center_xy[0], t.center_xy[1], t.top_z / 2), half, t.colour, t.friction
        )
        self.bodies: dict[str, int] = {o.name: self._object(o) for o in scene.objects}

    def replace_objects(self, scene: SceneSpec) -> None:
        """Removes every object body and creates those of ``scene`` (same table)."""
        for body in self.bodies.values():
            pybullet.removeBody(body, physicsClientId=self.client)
        self.scene = scene
        self.bodies = {o.name: self._object(o) for o in scene.objects}

    def place(self, placements: dict[str, Placement]) -> None:
        """Puts every object at rest at its placement, on the table top."""
        top = self.scene.table.top_z
        for obj in self.scene.objects:
            p = placements[obj.name]
            orn = pybullet.getQuaternionFromEuler((0.0, 0.0, p.yaw))
            self.set_pose(obj.name, (p.x, p.y, top + obj.half_height + 0.0005), orn)

    def body(self, name: str) -> int:
        """pybullet body id of an object; raises KeyError naming the scene's objects."""
        try:
            return self.bodies[name]
        except KeyError:
            known = ", ".join(self.bodies)
            raise KeyError(f"no object {name!r} in the scene (objects: {known})") from None

    def pose(self, name: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """World pose of an object's centre: (position (m), quaternion (x, y, z, w))."""
        pos, orn = pybullet.getBasePositionAndOrientation(
            self.body(name), physicsClientId=self.client
        )
        return tuple(pos), tuple(orn)

    def set_pose(self, name: str, position, orientation=(0.0, 0.0, 0.0, 1.0)) -> None:
        """Teleports an object to a pose with zero velocity."""
        body = self.body(name)
        pybullet.resetBasePositionAndOrientation(
            body, tuple(position), tuple(orientation), physicsClientId=self.client
        )
        pybullet.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    def info(self, name: str) -> ObjectInfo:
        """Ground truth about an object (see :class:`ObjectInfo`)."""
        self.body(name)
        o = self.scene.object(name)
        return ObjectInfo(o.name, o.shape, o.size, o.colour, o.mass)

    def _static_box(self, center, half_extents, colour, friction: float) -> int:
        c = self.client
        col = pybullet.createCollisionShape(
            pybullet.GEOM_BOX, halfExtents=half_extents, physicsClientId=c
        )
        vis = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=half_extents, rgbaColor=colour, physicsClientId=c
        )
        body = pybullet.createMultiBody(0.0, col, vis, basePosition=center, physicsClientId=c)
        pybullet.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=c)
        return body

    def _object(self, obj: ObjectSpec) -> int:
        c = self.client
        if obj.shape == "cylinder":
            radius, height = obj.size[0] / 2, obj.size[2]
            col = pybullet.createCollisionShape(
                pybullet.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=c
            )
            vis = pybullet.createVisualShape(
                pybullet.GEOM_CYLINDER, radius=radius, length=height, rgbaColor=obj.colour,
                physicsClientId=c,
            )  # fmt: skip
        else:
            half = tuple(s / 2 for s in obj.size)
            col = pybullet.createCollisionShape(
                pybullet.GEOM_BOX, halfExtents=half, physicsClientId=c
            )
            vis = pybullet.createVisualShape(
                pybullet.GEOM_BOX, halfExtents=half, rgbaColor=obj.colour, physicsClientId=c
            )
        body = pybullet.createMultiBody(obj.mass, col, vis, physicsClientId=c)
        pybullet.changeDynamics(
            body, -1, lateralFriction=obj.friction, spinningFriction=SPINNING_FRICTION,
            rollingFriction=ROLLING_FRICTION, physicsClientId=c,
        )  # fmt: skip
        return body
