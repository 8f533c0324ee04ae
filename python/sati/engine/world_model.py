"""The engine's world model: the perceived table and objects, with ids that stay stable across
re-perception.

Objects are what perception reports — never the simulator's ground truth. After every
perception the new detections are associated with the known objects by position, size and
colour (a greedy assignment on a combined cost); an action that moved an object on purpose
first records where it expects the object to be (:meth:`WorldModel.expect`), so that a pushed
or placed object keeps its id.
"""

from __future__ import annotations

import itertools
import math
import threading
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from sati.engine.naming import colour_name, shape_name, unique_names
from sati.engine.types import PerceivedObject
from sati.perception.tracking import AssociationParams, associate

#: A detection is a known stack when it is this close to the base (m, in the plane) ...
STACK_XY_TOLERANCE = 0.03
#: ... and this close to the base's and the top's heights added up (m).
STACK_HEIGHT_TOLERANCE = 0.02


@dataclass(frozen=True)
class Table:
    """The supporting plane, world frame."""

    normal: tuple[float, float, float]
    centroid: tuple[float, float, float]
    hull: tuple[tuple[float, float, float], ...]
    coefficients: tuple[float, float, float, float]

    @property
    def height(self) -> float:
        """z of the plane at the table's centroid."""
        return self.centroid[2]

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True when (x, y) lies inside the hull polygon, at least ``margin`` from its edges."""
        inside = bool(self.contains_points(np.array([[x, y]]))[0])
        if not inside or margin <= 0:
            return inside
        return _distance_to_polygon(np.array([x, y]), np.asarray(self.hull, dtype=float)[:, :2]) >= margin

    def contains_points(self, xy: np.ndarray) -> np.ndarray:
        """For (N, 2) points, whether each lies inside the hull polygon (even-odd rule)."""
        pts = np.asarray(self.hull, dtype=float)[:, :2]
        inside = np.zeros(len(xy), dtype=bool)
        if len(pts) < 3:
            return inside
        x, y = xy[:, 0], xy[:, 1]
        j = len(pts) - 1
        for i in range(len(pts)):
            xi, yi = pts[i]
            xj, yj = pts[j]
            inside ^= ((yi > y) != (yj > y)) & (x < (xj - xi) * (y - yi) / (yj - yi + 1e-12) + xi)
            j = i
        return inside


def _distance_to_polygon(p: np.ndarray, pts: np.ndarray) -> float:
    best = math.inf
    for a, b in zip(pts, np.roll(pts, -1, axis=0)):
        ab = b - a
        t = float(np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0))
        best = min(best, float(np.linalg.norm(p - (a + t * ab))))
    return best


class WorldModel:
    """Known objects (id -> PerceivedObject), the table, and the held object. Thread-safe."""

    def __init__(self, params: AssociationParams | None = None) -> None:
        self.params = params or AssociationParams()
        self._objects: dict[str, PerceivedObject] = {}
        self._expected: dict[str, tuple[float, float, float]] = {}
        self._held: PerceivedObject | None = None
        self._stacks: dict[str, str] = {}  # top object id -> the id of the object it rests on
        self._table: Table | None = None
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    # -- reading -------------------------------------------------------------------------------

    def objects(self) -> list[PerceivedObject]:
        """The objects on the table (not the held one), in id order."""
        with self._lock:
            return sorted(self._objects.values(), key=lambda o: int(o.id.split("-")[1]))

    def get(self, object_id: str) -> PerceivedObject:
        """The object with this id, on the table or held. Raises KeyError with a readable message."""
        with self._lock:
            if self._held is not None and self._held.id == object_id:
                return self._held
            try:
                return self._objects[object_id]
            except KeyError:
                known = ", ".join(f"{o.id} ({o.name})" for o in self._objects.values()) or "none"
                raise KeyError(f"no object with id {object_id!r}; known objects: {known}") from None

    @property
    def held(self) -> PerceivedObject | None:
        return self._held

    @property
    def table(self) -> Table | None:
        return self._table

    # -- changes made by actions ---------------------------------------------------------------

    def expect(self, object_id: str, position: tuple[float, float, float]) -> None:
        """Records where an action left an object, for the next association."""
        with self._lock:
            self._expected[object_id] = position

    def set_held(self, obj: PerceivedObject | None) -> None:
        """Moves an object into the hand (off the table) or, with None, empties the hand."""
        with self._lock:
            if obj is not None:
                self._objects.pop(obj.id, None)
                self._stacks = {t: b for t, b in self._stacks.items() if obj.id not in (t, b)}
            self._held = obj

    def stack_on(self, top_id: str, base_id: str) -> None:
        """Records that ``top_id`` rests on ``base_id``. Seen from above the two form one
        cluster; the next perceptions split it back into the two known boxes while its height
        says the top object is still there."""
        with self._lock:
            self._stacks[top_id] = base_id

    def put_down(self, obj: PerceivedObject) -> None:
        """The held object is back on the table at ``obj``'s pose (until re-perceived)."""
        with self._lock:
            self._held = None
            self._objects[obj.id] = obj
            self._expected[obj.id] = obj.position

    # -- perception ----------------------------------------------------------------------------

    def update(self, segment_result: dict[str, Any], round_footprints: dict[int, bool] | None = None) -> list[PerceivedObject]:
        """Replaces the table and objects with a ``segment`` result, keeping ids stable.

        Args:
            segment_result: the core's ``segment`` result (world frame).
            round_footprints: per detection index, whether its footprint looked round.

        Returns:
            The objects on the table after the update.
        """
        table = segment_result["table"]
        detections = [_detection(o, (round_footprints or {}).get(i, False)) for i, o in enumerate(segment_result["objects"])]
        with self._lock:
            detections = self._split_stacks(detections)
            self._table = Table(
                normal=tuple(table["normal"]), centroid=tuple(table["centroid"]),
                hull=tuple(tuple(p) for p in table["hull"]), coefficients=tuple(table["coefficients"]),
            )
            matches = self._associate(detections)
            updated: dict[str, PerceivedObject] = {}
            for index, det in enumerate(detections):
                object_id = matches.get(index) or f"obj-{next(self._ids)}"
                previous = self._objects.get(object_id)
                name = previous.name if previous is not None else det.name
                updated[object_id] = replace(det, id=object_id, name=name)
            self._objects = _with_unique_names(updated)
            self._expected.clear()
            return sorted(self._objects.values(), key=lambda o: int(o.id.split("-")[1]))

    def _split_stacks(self, detections: list[PerceivedObject]) -> list[PerceivedObject]:
        """Replaces each detection that is a known stack (base footprint, base + top height) by
        the base and the top object; forgets stacks whose top is no longer there."""
        out = list(detections)
        for top_id, base_id in list(self._stacks.items()):
            top, base = self._objects.get(top_id), self._objects.get(base_id)
            if top is None or base is None:
                self._stacks.pop(top_id, None)
                continue
            height = base.size[2] + top.size[2]
            match = next((d for d in out if math.dist(d.position[:2], base.position[:2]) < STACK_XY_TOLERANCE
                          and abs(d.size[2] - height) < STACK_HEIGHT_TOLERANCE), None)
            if match is None:
                self._stacks.pop(top_id, None)
                continue
            out.remove(match)
            base_z = match.position[2] - match.size[2] / 2 + base.size[2] / 2
            out.append(replace(base, id="", position=(base.position[0], base.position[1], base_z)))
            out.append(replace(top, id=""))
        return out

    def _associate(self, detections: list[PerceivedObject]) -> dict[int, str]:
        return associate(detections, self._objects, self._expected, self.params)


def _detection(raw: dict[str, Any], round_footprint: bool) -> PerceivedObject:
    size = tuple(float(v) for v in raw["size"])
    colour = tuple(float(c) / 255.0 for c in raw.get("mean_color", (128, 128, 128)))
    return PerceivedObject(
        id="", name=f"{colour_name(colour)} {shape_name(size, round_footprint)}",
        position=tuple(float(v) for v in raw["centroid"]),
        orientation=tuple(float(v) for v in raw["orientation"]),
        size=size, color=colour, point_count=int(raw.get("point_count", 0)),
    )


def _with_unique_names(objects: dict[str, PerceivedObject]) -> dict[str, PerceivedObject]:
    ids = sorted(objects, key=lambda i: int(i.split("-")[1]))
    bases = [objects[i].name.rsplit(" ", 1)[0] if objects[i].name.rsplit(" ", 1)[-1].isdigit() else objects[i].name for i in ids]
    return {i: replace(objects[i], name=n) for i, n in zip(ids, unique_names(bases))}
