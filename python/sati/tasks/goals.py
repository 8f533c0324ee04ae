"""Goals the operator can state, as typed frozen values.

A goal lowers itself to *requirements* on single objects (at a pose, in a region, out of a
region, on top of another). The planner works on requirements; the judge checks them on a layout
(perceived, or the simulator's truth). World frame, metres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from sati.engine.footprint import separation
from sati.tasks.layout import Layout, Placed

#: Default colour split for sorting: warm colours to the first region, cool to the second.
WARM = ("red", "orange", "yellow", "pink")
COOL = ("green", "cyan", "blue", "purple")
#: Edges of the table a line can run along: "near" (towards the robot, smallest x), "far",
#: "left" (+y) and "right" (-y).
EDGES = ("near", "far", "left", "right")
#: Least room (m) between a lined-up object's footprint and the table edge it lines up along.
LINE_EDGE_ROOM = 0.06


def _finite(*values: float) -> None:
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"expected a finite number, got {v!r}")


def _ids(ids: Iterable[str], what: str, minimum: int) -> tuple[str, ...]:
    out = tuple(ids)
    if len(out) < minimum or not all(isinstance(i, str) and i for i in out):
        raise ValueError(f"{what} needs at least {minimum} object id(s), got {out!r}")
    if len(set(out)) != len(out):
        raise ValueError(f"{what} names an object twice: {out!r}")
    return out


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle on the table (world frame, m)."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float
    name: str = "the region"

    def __post_init__(self) -> None:
        _finite(self.x_min, self.y_min, self.x_max, self.y_max)
        if self.x_max - self.x_min < 0.02 or self.y_max - self.y_min < 0.02:
            raise ValueError(f"{self.name} must be at least 2 cm on each side, got "
                             f"x {self.x_min:.3f}..{self.x_max:.3f}, y {self.y_min:.3f}..{self.y_max:.3f}")

    @staticmethod
    def around(x: float, y: float, half: float, name: str = "the region") -> Region:
        """A square of half side ``half`` centred at (x, y)."""
        return Region(x - half, y - half, x + half, y + half, name)

    @property
    def center(self) -> tuple[float, float]:
        return (self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) lies inside, at least ``margin`` (m) from the edges."""
        return (self.x_min + margin <= x <= self.x_max - margin) and (self.y_min + margin <= y <= self.y_max - margin)

    def polygon(self) -> np.ndarray:
        return np.array([[self.x_min, self.y_min], [self.x_max, self.y_min],
                         [self.x_max, self.y_max], [self.x_min, self.y_max]])

    def holds(self, obj: Placed) -> bool:
        """The object is in the region: its centre lies inside (the planner aims for the whole
        footprint inside; the judge allows for the placing error)."""
        return self.contains(obj.x, obj.y)

    def touches(self, obj: Placed) -> bool:
        """The object's footprint overlaps the region."""
        return separation(self.polygon(), obj.footprint()) < 0.0


# -- requirements on single objects -------------------------------------------------------------


@dataclass(frozen=True)
class AtPose:
    """The object stands on the table at (x, y), turned to yaw (None: any yaw)."""

    object_id: str
    x: float
    y: float
    yaw: float | None = None
    tolerance: float = 0.025  #: m in the plane

    def met(self, layout: Layout) -> bool:
        o = layout[self.object_id]
        return layout.on_table(o) and math.dist((o.x, o.y), (self.x, self.y)) <= self.tolerance

    def describe(self, layout: Layout) -> str:
        return f"{layout.name(self.object_id)} at ({self.x:.2f}, {self.y:.2f})"


@dataclass(frozen=True)
class InRegion:
    """The object stands on the table inside the region."""

    object_id: str
    region: Region

    def met(self, layout: Layout) -> bool:
        o = layout[self.object_id]
        return layout.on_table(o) and self.region.holds(o)

    def describe(self, layout: Layout) -> str:
        return f"{layout.name(self.object_id)} in {self.region.name}"


@dataclass(frozen=True)
class OutOfRegion:
    """No part of the object lies in the region."""

    object_id: str
    region: Region

    def met(self, layout: Layout) -> bool:
        return not self.region.touches(layout[self.object_id])

    def describe(self, layout: Layout) -> str:
        return f"{layout.name(self.object_id)} out of {self.region.name}"


@dataclass(frozen=True)
class OnTop:
    """The object rests on ``base_id``, centred within ``tolerance``."""

    object_id: str
    base_id: str
    tolerance: float = 0.025

    def met(self, layout: Layout) -> bool:
        top, base = layout[self.object_id], layout[self.base_id]
        below = layout.resting_on(top)
        return below is not None and below.id == base.id and math.dist((top.x, top.y), (base.x, base.y)) <= self.tolerance

    def describe(self, layout: Layout) -> str:
        return f"{layout.name(self.object_id)} on {layout.name(self.base_id)}"


Requirement = AtPose | InRegion | OutOfRegion | OnTop


# -- goals ----------------------------------------------------------------------------------------


class _Goal:
    """What every goal offers: its requirements on a layout, whether they hold, and words."""

    kind: str = ""

    def requirements(self, layout: Layout) -> list[Requirement]:
        raise NotImplementedError

    def unmet(self, layout: Layout) -> list[Requirement]:
        return [r for r in self.requirements(layout) if not r.met(layout)]

    def satisfied(self, layout: Layout) -> bool:
        """Whether every requirement holds in ``layout``.

        Raises:
            KeyError: the goal names an object that is not in the layout.
        """
        return not self.unmet(layout)

    def describe(self, layout: Layout) -> str:
        return "; ".join(r.describe(layout) for r in self.requirements(layout))

    def object_ids(self) -> tuple[str, ...]:
        return ()


@dataclass(frozen=True)
class Tower(_Goal):
    """Objects stacked in order, the first at the bottom: ``Tower(("b", "a"))`` puts a on b."""

    ids: tuple[str, ...]
    kind = "tower"

    def __post_init__(self) -> None:
        object.__setattr__(self, "ids", _ids(self.ids, "a tower", 2))

    def requirements(self, layout: Layout) -> list[Requirement]:
        return [OnTop(top, base) for base, top in zip(self.ids, self.ids[1:])]

    def object_ids(self) -> tuple[str, ...]:
        return self.ids


def stack(top_id: str, base_id: str) -> Tower:
    """The goal "stack ``top_id`` on ``base_id``"."""
    return Tower((base_id, top_id))


@dataclass(frozen=True)
class PutInRegion(_Goal):
    """Put one object in a region."""

    object_id: str
    region: Region
    kind = "put_in_region"

    def __post_init__(self) -> None:
        _ids((self.object_id,), "putting in a region", 1)

    def requirements(self, layout: Layout) -> list[Requirement]:
        return [InRegion(self.object_id, self.region)]

    def object_ids(self) -> tuple[str, ...]:
        return (self.object_id,)


@dataclass(frozen=True)
class ClearRegion(_Goal):
    """Nothing may stand in the region (a rectangle dragged on the table)."""

    region: Region
    kind = "clear_region"

    def requirements(self, layout: Layout) -> list[Requirement]:
        return [OutOfRegion(o.id, self.region) for o in layout.objects.values()]

    def describe(self, layout: Layout) -> str:
        return f"nothing in {self.region.name}"


@dataclass(frozen=True)
class LineUp(_Goal):
    """Objects in a row along a table edge, in the given order (from the robot's right for the
    near and far edges, from the near edge for the side edges), ``inset`` from that edge and
    ``gap`` apart, each turned square to the edge."""

    ids: tuple[str, ...]
    edge: str = "near"
    inset: float = 0.12  #: m from the edge to the row's centre line
    gap: float = 0.03    #: m between neighbouring footprints
    start: float | None = None  #: where the row starts along the edge (m); None: centred

    kind = "line_up"

    def __post_init__(self) -> None:
        object.__setattr__(self, "ids", _ids(self.ids, "a line", 2))
        if self.edge not in EDGES:
            raise ValueError(f"unknown edge {self.edge!r}; one of {', '.join(EDGES)}")
        _finite(self.inset, self.gap)
        if self.inset <= 0 or self.gap < 0:
            raise ValueError(f"inset must be > 0 and gap >= 0, got {self.inset} and {self.gap}")

    def requirements(self, layout: Layout) -> list[Requirement]:
        hull = np.asarray(layout.table.hull, dtype=float)[:, :2]
        (x0, y0), (x1, y1) = hull.min(axis=0), hull.max(axis=0)
        along_y = self.edge in ("near", "far")
        fixed = {"near": x0 + self.inset, "far": x1 - self.inset, "left": y1 - self.inset,
                 "right": y0 + self.inset}[self.edge]
        lengths = [layout[i].size[1] if along_y else layout[i].size[0] for i in self.ids]
        total = sum(lengths) + self.gap * (len(lengths) - 1)
        lo, hi = (y0, y1) if along_y else (x0, x1)
        pos = (lo + hi) / 2 - total / 2 if self.start is None else self.start
        out: list[Requirement] = []
        for object_id, length in zip(self.ids, lengths):
            centre = pos + length / 2
            depth = layout[object_id].size[0] if along_y else layout[object_id].size[1]
            inward = 1.0 if self.edge in ("near", "right") else -1.0
            edge_line = {"near": x0, "far": x1, "left": y1, "right": y0}[self.edge]
            across = edge_line + inward * max(abs(fixed - edge_line), depth / 2 + LINE_EDGE_ROOM)
            x, y = (across, centre) if along_y else (centre, across)
            out.append(AtPose(object_id, x, y, 0.0))
            pos += length + self.gap
        return out

    def object_ids(self) -> tuple[str, ...]:
        return self.ids


@dataclass(frozen=True)
class SortByColour(_Goal):
    """Objects of the first colour group into the first region, of the second into the second.
    ``ids`` limits the sort to some objects (None: every object whose colour is in a group)."""

    regions: tuple[Region, Region]
    groups: tuple[tuple[str, ...], tuple[str, ...]] = (WARM, COOL)
    ids: tuple[str, ...] | None = None
    kind = "sort_by_colour"

    def __post_init__(self) -> None:
        if len(self.regions) != 2 or len(self.groups) != 2:
            raise ValueError("sorting needs two regions and two colour groups")
        if set(self.groups[0]) & set(self.groups[1]):
            raise ValueError(f"a colour is in both groups: {sorted(set(self.groups[0]) & set(self.groups[1]))}")
        if self.ids is not None:
            object.__setattr__(self, "ids", _ids(self.ids, "sorting", 1))

    def requirements(self, layout: Layout) -> list[Requirement]:
        out: list[Requirement] = []
        chosen = self.ids if self.ids is not None else tuple(layout.objects)
        for object_id in chosen:
            colour = layout[object_id].colour
            for region, group in zip(self.regions, self.groups):
                if colour in group:
                    out.append(InRegion(object_id, region))
        return out

    def object_ids(self) -> tuple[str, ...]:
        return self.ids or ()


@dataclass(frozen=True)
class ObjectPose:
    """A target pose for one object on the table (a dragged ghost)."""

    object_id: str
    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        _finite(self.x, self.y, self.yaw)


@dataclass(frozen=True)
class TargetPoses(_Goal):
    """Several objects at target poses at once."""

    poses: tuple[ObjectPose, ...]
    kind = "target_poses"

    def __post_init__(self) -> None:
        object.__setattr__(self, "poses", tuple(self.poses))
        _ids((p.object_id for p in self.poses), "target poses", 1)

    def requirements(self, layout: Layout) -> list[Requirement]:
        return [AtPose(p.object_id, p.x, p.y, p.yaw) for p in self.poses]

    def object_ids(self) -> tuple[str, ...]:
        return tuple(p.object_id for p in self.poses)


Goal = Tower | PutInRegion | ClearRegion | LineUp | SortByColour | TargetPoses
#: Every goal kind, by its ``kind`` name (one list: the bench, the GUI and the docs read it).
GOAL_KINDS: dict[str, type] = {g.kind: g for g in (Tower, PutInRegion, ClearRegion, LineUp, SortByColour, TargetPoses)}
