"""Matching detections to known objects across frames: the one implementation that both the
engine's world model and ``sati perceive`` on a sequence use.

A detection and a known object are compared by in-plane distance, size (the two footprint
sides sorted, then the height) and colour; the costs add up and a greedy assignment on the
cheapest pairs gives each detection at most one known object (and each known object at most one
detection). Positions must be in a frame whose x, y span the support plane (the world frame
of the engine, the table frame of ``sati perceive``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol


@dataclass(frozen=True)
class AssociationParams:
    """How detections are matched to known objects. Costs add up; a pair whose cost exceeds
    ``max_cost`` is not matched (the detection becomes a new object).

    Attributes:
        position_scale: metres of in-plane distance that cost 1.
        size_scale: metres of size difference (L1 over the three sides) that cost 1.
        colour_scale: RGB distance (0..1 components, Euclidean) that costs 1.
        max_cost: the largest cost of a match.
    """

    position_scale: float = 0.05
    size_scale: float = 0.05
    colour_scale: float = 0.25
    max_cost: float = 3.0


class Trackable(Protocol):
    """What matching reads of a detection or a known object."""

    @property
    def position(self) -> Sequence[float]: ...  # metres; x, y in the support plane

    @property
    def size(self) -> Sequence[float]: ...  # metres (along box x, along box y, height)

    @property
    def color(self) -> Sequence[float]: ...  # (r, g, b), 0..1


def association_cost(det: Trackable, known: Trackable, where: Sequence[float], params: AssociationParams) -> float:
    """The cost of matching ``det`` to ``known``, which is expected at ``where`` (metres)."""
    det_size = sorted(det.size[:2]) + [det.size[2]]
    known_size = sorted(known.size[:2]) + [known.size[2]]
    return (
        math.dist(det.position[:2], where[:2]) / params.position_scale
        + sum(abs(a - b) for a, b in zip(det_size, known_size)) / params.size_scale
        + math.dist(det.color, known.color) / params.colour_scale
    )


def associate(
    detections: Sequence[Trackable],
    known: Mapping[str, Trackable],
    expected: Mapping[str, Sequence[float]] | None = None,
    params: AssociationParams | None = None,
) -> dict[int, str]:
    """Matches detections to known objects (greedy on the cheapest pairs).

    Args:
        detections: this frame's objects.
        known: the known objects by id.
        expected: where an action left some known objects (id -> position), used instead of
            their last seen position.
        params: the cost weights and the largest cost of a match.

    Returns:
        detection index -> known id, for the matched detections only.
    """
    p = params or AssociationParams()
    where_of = expected or {}
    pairs = []
    for index, det in enumerate(detections):
        for object_id, obj in known.items():
            cost = association_cost(det, obj, where_of.get(object_id, obj.position), p)
            if cost <= p.max_cost:
                pairs.append((cost, index, object_id))
    matches: dict[int, str] = {}
    taken: set[str] = set()
    for _cost, index, object_id in sorted(pairs):
        if index in matches or object_id in taken:
            continue
        matches[index] = object_id
        taken.add(object_id)
    return matches


@dataclass(frozen=True)
class Track:
    """A detection as matching sees it (positions in the table frame)."""

    position: tuple[float, float, float]
    size: tuple[float, float, float]
    color: tuple[float, float, float]


class Tracker:
    """Stable ids (``obj-1``, ``obj-2``, ...) over a sequence of frames, for ``sati perceive``:
    the objects of the last frame are the known objects of the next."""

    def __init__(self, params: AssociationParams | None = None) -> None:
        self.params = params or AssociationParams()
        self._known: dict[str, Track] = {}
        self._ids = itertools.count(1)

    def update(self, detections: Sequence[Track]) -> list[str]:
        """Assigns an id to each detection of a new frame, in order; unmatched ones get new ids."""
        matches = associate(detections, self._known, None, self.params)
        ids = [matches.get(i) or f"obj-{next(self._ids)}" for i in range(len(detections))]
        self._known = dict(zip(ids, detections))
        return ids
