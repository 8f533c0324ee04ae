"""Finding free spots on the table: where to put an object out of the way, or inside a region."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from sati.engine.footprint import footprint, separation
from sati.tasks.goals import Region
from sati.tasks.layout import Layout, Placed


@dataclass(frozen=True)
class SpotParams:
    """How free spots are searched.

    Attributes:
        grid: spacing of the candidate grid (m).
        clearance: smallest gap from a spot's footprint to another object's (m).
        region_clearance: the same gap inside a region the object is put into (m): regions are
            filled more tightly than the table.
        table_margin: smallest distance from a spot's footprint to the table edge (m).
        region_margin: smallest distance from a spot's footprint to a region's edge, inside (m).
        reach_tries: candidates checked for reach before giving up (each costs a planning call).
    """

    grid: float = 0.035
    clearance: float = 0.025
    region_clearance: float = 0.012
    table_margin: float = 0.04
    region_margin: float = 0.01
    reach_tries: int = 4


def _table_box(layout: Layout) -> tuple[float, float, float, float]:
    hull = np.asarray(layout.table.hull, dtype=float)[:, :2]
    (x0, y0), (x1, y1) = hull.min(axis=0), hull.max(axis=0)
    return float(x0), float(y0), float(x1), float(y1)


def free_spots(layout: Layout, obj: Placed, *, params: SpotParams, inside: Region | None = None,
               keep_clear: Sequence[np.ndarray] = (), near: tuple[float, float] | None = None,
               extra: Sequence[np.ndarray] = ()) -> list[tuple[float, float]]:
    """Spots (x, y) where ``obj`` (turned square, yaw 0) fits on the table without touching
    another object, the ``keep_clear`` polygons or the ``extra`` footprints; inside ``inside``
    when given. Sorted by distance to ``near`` (the region's centre, else the object)."""
    x0, y0, x1, y1 = (inside.x_min, inside.y_min, inside.x_max, inside.y_max) if inside else _table_box(layout)
    xs = np.arange(x0 + obj.size[0] / 2, x1 - obj.size[0] / 2 + 1e-9, params.grid / 2 if inside else params.grid)
    ys = np.arange(y0 + obj.size[1] / 2, y1 - obj.size[1] / 2 + 1e-9, params.grid / 2 if inside else params.grid)
    if near is None:
        near = inside.center if inside else (obj.x, obj.y)
    half_diagonal = math.hypot(obj.size[0], obj.size[1]) / 2
    spots = []
    for x in xs:
        for y in ys:
            fp = footprint(float(x), float(y), 0.0, obj.size[0], obj.size[1])
            if not on_table(layout, fp, params.table_margin, inner=(x, y, half_diagonal)):
                continue
            if inside is not None and not all(inside.contains(float(cx), float(cy), params.region_margin) for cx, cy in fp):
                continue
            if layout.overlapping(fp, params.region_clearance if inside else params.clearance, ignore=(obj.id,)):
                continue
            if any(separation(fp, zone) < params.clearance for zone in (*keep_clear, *extra)):
                continue
            spots.append((float(x), float(y)))
    spots.sort(key=lambda p: math.dist(p, near))
    return spots


def on_table(layout: Layout, fp: np.ndarray, margin: float,
             inner: tuple[float, float, float] | None = None) -> bool:
    """Whether every corner of the footprint ``fp`` lies on the table, ``margin`` (m) from its
    edge. ``inner`` = (x, y, radius): a centre far enough inside settles it without the corners."""
    if inner is not None and layout.table.contains(float(inner[0]), float(inner[1]), margin + inner[2]):
        return True
    return all(layout.table.contains(float(cx), float(cy), margin) for cx, cy in fp)


def first_reachable(spots: list[tuple[float, float]], reachable: Callable[[float, float], bool],
                    tries: int) -> tuple[float, float] | None:
    """The first of ``spots`` that ``reachable`` accepts, checking at most ``tries`` of them."""
    for x, y in spots[:tries]:
        if reachable(x, y):
            return x, y
    return None
