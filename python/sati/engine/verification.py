"""Verified outcomes: after every action the engine re-perceives and compares what the camera
sees with what the action should have achieved. A mismatch is ActionFailed("outcome_mismatch")
with a message in the operator's words ("red cube is 31 cm from the place target").

The tolerances are :class:`~sati.engine.verify_params.VerifyParams` (documented in
docs/engine.md); the benchmark's ground-truth judge (``sati bench actions``) uses the same ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from sati.engine.errors import ActionFailed
from sati.engine.naming import is_round
from sati.engine.types import PerceivedObject

if TYPE_CHECKING:
    from sati.engine.workspace import Workspace


def _cm(metres: float) -> str:
    return f"{metres * 100:.0f} cm" if metres >= 0.02 else f"{metres * 100:.1f} cm"


def seen_as(ws: Workspace, obj: PerceivedObject, known: set[str] | None = None) -> PerceivedObject | None:
    """The object as the camera sees it now: by its id, else the most similar detection (size
    and colour) that is not another known object — an object that ended far from where it was
    expected is re-detected under a new id. None when nothing like it is on the table."""
    objects = ws.world.objects()
    same = next((o for o in objects if o.id == obj.id), None)
    if same is not None:
        return same
    known = known or set()
    candidates = [o for o in objects if o.id not in known]

    def unlike(o: PerceivedObject) -> float:
        sizes = sum(abs(a - b) for a, b in zip(sorted(o.size[:2]) + [o.size[2]], sorted(obj.size[:2]) + [obj.size[2]]))
        return sizes / 0.05 + math.dist(o.color, obj.color) / 0.25

    best = min(candidates, key=unlike, default=None)
    return best if best is not None and unlike(best) < 3.0 else None


def _yaw_gap(a: float, b: float, period: float) -> float:
    d = (a - b) % period
    return min(d, period - d)


def yaw_period(obj: PerceivedObject) -> float | None:
    """The yaw symmetry of a box footprint: pi, pi/2 for squarish, None for round objects."""
    if is_round(obj.name):
        return None
    sx, sy = obj.size[0], obj.size[1]
    return math.pi / 2 if max(sx, sy) / max(min(sx, sy), 1e-6) < 1.15 else math.pi


class Expectation:
    """What the camera should see after an action; :meth:`check` raises when it does not."""

    def check(self, ws: Workspace) -> None:  # pragma: no cover - abstract
        raise NotImplementedError


def mismatch(message: str) -> ActionFailed:
    """The failure of a verification, with the operator's words."""
    return ActionFailed("outcome_mismatch", message)


@dataclass(frozen=True)
class Rests(Expectation):
    """The object stands upright on the table at (x, y), with ``yaw`` when given."""

    obj: PerceivedObject
    x: float
    y: float
    yaw: float | None
    what: str = "the place target"
    others: frozenset[str] = frozenset()

    def check(self, ws: Workspace) -> None:
        p = ws.params.verify
        seen = seen_as(ws, self.obj, set(self.others))
        if seen is None:
            raise mismatch(f"{self.obj.name} is not seen on the table after the release: it fell off or "
                           "is hidden")
        off = math.dist(seen.position[:2], (self.x, self.y))
        if off > p.place_position:
            raise mismatch(f"{self.obj.name} is {_cm(off)} from {self.what}: it moved after the release")
        check_upright(ws, self.obj, seen)
        period = yaw_period(self.obj)
        if self.yaw is not None and period is not None and _yaw_gap(seen.yaw, self.yaw, period) > p.place_yaw:
            gap = _yaw_gap(seen.yaw, self.yaw, period)
            raise mismatch(f"{self.obj.name} is turned {math.degrees(gap):.0f}° from the requested direction")


def check_upright(ws: Workspace, obj: PerceivedObject, seen: PerceivedObject) -> None:
    """Raises when the seen height differs from the known one (the object tipped over)."""
    gap = abs(seen.size[2] - obj.size[2])
    if gap > ws.params.verify.upright_height:
        raise mismatch(f"{obj.name} is not upright: it is {_cm(seen.size[2])} tall instead of "
                       f"{_cm(obj.size[2])}")


@dataclass(frozen=True)
class StacksOn(Expectation):
    """The object rests centred on ``base``."""

    obj: PerceivedObject
    base: PerceivedObject
    others: frozenset[str] = frozenset()

    def check(self, ws: Workspace) -> None:
        p = ws.params.verify
        base = seen_as(ws, self.base, set(self.others) - {self.base.id})
        top = next((o for o in ws.world.objects() if o.id == self.obj.id), None)
        if base is None:
            raise mismatch(f"{self.base.name} is not seen on the table any more after the stack")
        if top is None:
            loose = seen_as(ws, self.obj, set(self.others) | {base.id})
            where = "" if loose is None else f": it is on the table {_cm(math.dist(loose.position[:2], base.position[:2]))} " \
                                             f"from {self.base.name}"
            raise mismatch(f"{self.obj.name} is not on {self.base.name}{where}")
        off = math.dist(top.position[:2], base.position[:2])
        if off > p.stack_centre:
            raise mismatch(f"{self.obj.name} is {_cm(off)} off the centre of {self.base.name}")
        expected_top = base.position[2] + base.size[2] / 2 + self.obj.size[2]
        top_z = top.position[2] + top.size[2] / 2
        if abs(top_z - expected_top) > p.stack_height:
            raise mismatch(f"{self.obj.name} does not rest on {self.base.name}: its top is "
                           f"{_cm(abs(top_z - expected_top))} from where it should be")


@dataclass(frozen=True)
class Pushed(Expectation):
    """The object moved from ``start`` towards (x, y) and ended near it."""

    obj: PerceivedObject
    x: float
    y: float
    others: frozenset[str] = frozenset()
    tolerance: float | None = None  #: within this of the target (default: push_target)

    def check(self, ws: Workspace) -> None:
        p = ws.params.verify
        seen = seen_as(ws, self.obj, set(self.others))
        if seen is None:
            raise mismatch(f"{self.obj.name} is not seen on the table after the push: it fell off or is hidden")
        start = self.obj.position[:2]
        wanted = math.dist(start, (self.x, self.y))
        ux, uy = (self.x - start[0]) / wanted, (self.y - start[1]) / wanted
        moved = (seen.position[0] - start[0]) * ux + (seen.position[1] - start[1]) * uy
        off = math.dist(seen.position[:2], (self.x, self.y))
        limit = p.push_target if self.tolerance is None else self.tolerance
        if moved < p.push_fraction * wanted:
            raise mismatch(f"{self.obj.name} moved {_cm(max(moved, 0.0))} of the {_cm(wanted)} asked for; "
                           f"it is {_cm(off)} from the target")
        if off > limit:
            raise mismatch(f"{self.obj.name} is {_cm(off)} from the push target")
        check_upright(ws, self.obj, seen)  # tipped over, or pushed onto something


@dataclass(frozen=True)
class Held(Expectation):
    """The object is in the hand: the fingers stopped on it, it left the table, and it stands in
    the hand as it stood on the table (``tilt``: measured at the lift pose, None when the camera
    saw too little of it to judge)."""

    obj: PerceivedObject
    side: str
    others: frozenset[str] = frozenset()
    tilt: float | None = None

    def check(self, ws: Workspace) -> None:
        # A wide object is held with the fingers nearly open: only "closed on nothing" is told here.
        if not ws.gripper_holds(self.side):
            raise mismatch(f"{self.obj.name} is not in the {self.side} hand: the fingers closed on nothing")
        for o in ws.world.objects():
            if o.id in self.others:
                continue
            left_behind = math.dist(o.position[:2], self.obj.position[:2]) < ws.params.verify.unheld_radius
            if left_behind and seen_as(ws, self.obj, set(self.others)) is o:
                raise mismatch(f"{self.obj.name} is still on the table where it was: the hand did not lift it")
        if self.tilt is not None and self.tilt > ws.params.verify.held_tilt:
            raise mismatch(f"{self.obj.name} tilted {math.degrees(self.tilt):.0f}° in the hand: put down, it "
                           "would not stand upright")


@dataclass(frozen=True)
class AllOf(Expectation):
    """Several expectations; the first that fails is reported."""

    parts: tuple[Expectation, ...] = field(default_factory=tuple)

    def check(self, ws: Workspace) -> None:
        for part in self.parts:
            part.check(ws)
