"""A layout: where each object is, as one value the goals, the planner and the judge all read.

A layout is built from the engine's perceived objects (what the planner knows) or from the
simulator's true poses (what the bench's judge trusts). Poses are in the world frame (z up),
lengths in metres, angles in radians.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from sati.engine.footprint import footprint, separation
from sati.engine.naming import colour_name
from sati.engine.types import PerceivedObject
from sati.engine.world_model import Table


@dataclass(frozen=True)
class Placed:
    """One object of a layout.

    Attributes:
        id: the engine's stable object id ("obj-3").
        name: its human-readable name ("red box").
        x, y: centre of its footprint (m, world frame).
        z: height of its box centre (m, world frame).
        yaw: rotation of its box x axis about the vertical (rad).
        size: box extents (sx, sy, sz) along its own axes (m).
        colour: the colour word of its mean colour ("red").
    """

    id: str
    name: str
    x: float
    y: float
    z: float
    yaw: float
    size: tuple[float, float, float]
    colour: str

    @property
    def bottom(self) -> float:
        return self.z - self.size[2] / 2

    @property
    def top(self) -> float:
        return self.z + self.size[2] / 2

    def footprint(self) -> np.ndarray:
        """Corners (4, 2) of the footprint on the table."""
        return footprint(self.x, self.y, self.yaw, self.size[0], self.size[1])

    def moved(self, x: float, y: float, z: float, yaw: float) -> Placed:
        return replace(self, x=x, y=y, z=z, yaw=yaw)


@dataclass(frozen=True)
class Layout:
    """The objects of a scene by id, and the table they stand on (world frame)."""

    objects: Mapping[str, Placed]
    table: Table

    @property
    def table_z(self) -> float:
        return self.table.height

    @staticmethod
    def from_perceived(objects: Iterable[PerceivedObject], table: Table) -> Layout:
        """The layout perception reports."""
        return Layout({o.id: placed_from(o) for o in objects}, table)

    def __getitem__(self, object_id: str) -> Placed:
        try:
            return self.objects[object_id]
        except KeyError:
            known = ", ".join(sorted(self.objects)) or "none"
            raise KeyError(f"no object {object_id!r} in the scene (known: {known})") from None

    def __contains__(self, object_id: object) -> bool:
        return object_id in self.objects

    def with_object(self, obj: Placed) -> Layout:
        return Layout({**self.objects, obj.id: obj}, self.table)

    def name(self, object_id: str) -> str:
        return self.objects[object_id].name if object_id in self.objects else object_id

    def on_table(self, obj: Placed, tolerance: float = 0.015) -> bool:
        """Whether the object rests on the table top (not on another object)."""
        return obj.bottom < self.table_z + tolerance

    def resting_on(self, top: Placed, tolerance: float = 0.02) -> Placed | None:
        """The object ``top`` rests on, or None when it stands on the table."""
        if self.on_table(top):
            return None
        below = [o for o in self.objects.values() if o.id != top.id and abs(o.top - top.bottom) < tolerance
                 and separation(o.footprint(), top.footprint()) < 0.0]
        return min(below, key=lambda o: math.dist((o.x, o.y), (top.x, top.y)), default=None)

    def above(self, base: Placed) -> list[Placed]:
        """The objects resting directly on ``base``."""
        return [o for o in self.objects.values() if o.id != base.id and
                (r := self.resting_on(o)) is not None and r.id == base.id]

    def overlapping(self, fp: np.ndarray, margin: float, ignore: Iterable[str] = ()) -> list[Placed]:
        """Objects whose footprint comes closer than ``margin`` (m) to the footprint ``fp``."""
        skip = set(ignore)
        centre = fp.mean(axis=0)
        radius = float(np.max(np.linalg.norm(fp - centre, axis=1)))
        return [o for o in self.objects.values() if o.id not in skip
                and math.dist(centre, (o.x, o.y)) < radius + math.hypot(o.size[0], o.size[1]) / 2 + margin
                and separation(fp, o.footprint()) < margin]


def placed_from(obj: PerceivedObject) -> Placed:
    """A perceived object as a layout entry."""
    size = (float(obj.size[0]), float(obj.size[1]), float(obj.size[2]))
    return Placed(obj.id, obj.name, float(obj.position[0]), float(obj.position[1]), float(obj.position[2]),
                  float(obj.yaw), size, colour_name(obj.color))


def table_from(description: dict | None) -> Table:
    """The engine's table from ``Session.table()``. Raises ValueError when none was perceived."""
    if description is None:
        raise ValueError("no table has been perceived yet")
    return Table(normal=tuple(description["normal"]), centroid=tuple(description["centroid"]),
                 hull=tuple(tuple(p) for p in description["hull"]),
                 coefficients=tuple(description["coefficients"]))
