"""The task planner: a depth-first search over moves (pick + place, pick + stack) with the
engine's geometric feasibility checks, from what is perceived to a layout where the goal holds.

At each search node the unmet requirements of the goal are taken in the goal's order; each
offers one candidate move: the move that meets it, or, when something is in the way (an object
on top, an object where it should go, a full region), moving that blocker to a free spot first.
A candidate whose grasp or target the engine cannot reach is skipped, with its reason kept; when
no candidate works the plan says why, with the object names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sati.engine.footprint import footprint, separation
from sati.tasks.checks import Checks
from sati.tasks.goals import AtPose, Goal, InRegion, OnTop, OutOfRegion, Requirement
from sati.tasks.layout import Layout, Placed
from sati.tasks.plan import Plan, Step
from sati.tasks.spots import SpotParams, first_reachable, free_spots, on_table


@dataclass(frozen=True)
class PlannerParams:
    """Settings of the task planner.

    Attributes:
        max_moves: longest sequence of moves searched (each move is two engine actions).
        max_nodes: search nodes expanded before giving up.
        target_clearance: gap kept between a target footprint and other objects (m).
        spots: how free spots are found.
    """

    max_moves: int = 16
    max_nodes: int = 60
    target_clearance: float = 0.015
    spots: SpotParams = field(default_factory=SpotParams)


@dataclass(frozen=True)
class Move:
    """Carry one object to a table pose (x, y, yaw) or onto another object (on_id)."""

    object_id: str
    reason: str
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    on_id: str | None = None


class _Dead(Exception):
    """No candidate move works here; ``reason`` says why in plain words."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class _Search:
    goal: Goal
    checks: Checks
    params: PlannerParams
    start: Layout
    held: str | None
    keep_clear: list[np.ndarray]
    nodes: int = 0
    reasons: list[str] = field(default_factory=list)
    why_none: str | None = None  #: at the last node expanded: why its first choices failed

    # -- candidate moves -----------------------------------------------------------------------

    def candidates(self, layout: Layout) -> list[Move]:
        unmet = self.goal.unmet(layout)
        mark = len(self.reasons)
        firsts = [self._candidate(layout, req, unmet) for req in unmet]
        # why nothing works here: what stopped the first choices, before any second one
        self.why_none = self.reasons[-1] if len(self.reasons) > mark else None
        seconds = [self._second_choice(layout, req) for req in unmet]
        out: list[Move] = []
        for move in (*firsts, *seconds):  # every first choice before any second one
            if move is not None and move not in out:
                out.append(move)
        return out

    def _second_choice(self, layout: Layout, req: Requirement) -> Move | None:
        """What the search tries when the first choices fail: for a region that something not
        wanted there still touches, moving that squatter out first (filled around it, the
        region may leave it boxed in, too close to grasp)."""
        if not isinstance(req, InRegion):
            return None
        squatters = self._squatters(layout, layout[req.object_id], req)
        if not squatters:
            return None
        return self._park(layout, squatters[0], f"{squatters[0].name} stands in {req.region.name}")

    def _squatters(self, layout: Layout, obj: Placed, req: InRegion) -> list[Placed]:
        return [o for o in layout.objects.values() if o.id != obj.id and req.region.touches(o)
                and not self._wanted_in(o, req)]

    def _candidate(self, layout: Layout, req: Requirement, unmet: list[Requirement]) -> Move | None:
        obj = layout[req.object_id]
        on_it = layout.above(obj)
        if on_it:
            return self._park(layout, on_it[0], f"{on_it[0].name} is on {obj.name}, which has to move")
        if isinstance(req, OnTop):
            base = layout[req.base_id]
            if any(isinstance(r, OnTop) and r.object_id == base.id for r in unmet):
                return None  # the lower level of the tower first
            return self._onto(layout, obj, base)
        if isinstance(req, AtPose):
            return self._to_pose(layout, obj, req)
        if isinstance(req, InRegion):
            return self._into_region(layout, obj, req)
        if isinstance(req, OutOfRegion):
            return self._park(layout, obj, f"{obj.name} is in {req.region.name}")
        raise TypeError(f"unknown requirement {req!r}")

    def _onto(self, layout: Layout, obj: Placed, base: Placed) -> Move | None:
        others = [o for o in layout.above(base) if o.id != obj.id]
        if others:
            return self._park(layout, others[0], f"{others[0].name} is on {base.name}, where {obj.name} goes")
        if not self._movable(layout, obj, base.x, base.y, on_id=base.id):
            return None
        return Move(obj.id, f"the goal: {obj.name} on {base.name}", base.x, base.y, base.yaw, on_id=base.id)

    def _to_pose(self, layout: Layout, obj: Placed, req: AtPose) -> Move | None:
        yaw = obj.yaw if req.yaw is None else req.yaw
        fp = footprint(req.x, req.y, yaw, obj.size[0], obj.size[1])
        if not on_table(layout, fp, self.params.spots.table_margin):
            self.reasons.append(f"the target of {obj.name} at ({req.x:.2f}, {req.y:.2f}) is too close to the table edge")
            return None
        blockers = layout.overlapping(fp, self.params.target_clearance, ignore=(obj.id,))
        if blockers:
            return self._park(layout, blockers[0], f"{blockers[0].name} stands where {obj.name} should go")
        if not self._movable(layout, obj, req.x, req.y):
            return None
        return Move(obj.id, f"the goal: {req.describe(layout)}", req.x, req.y, yaw)

    def _into_region(self, layout: Layout, obj: Placed, req: InRegion) -> Move | None:
        spots = free_spots(layout, obj, params=self.params.spots, inside=req.region, extra=self._targets(layout, obj),
                           near=self._packing_corner(layout, obj, req))
        if not spots:
            squatters = self._squatters(layout, obj, req)
            if not squatters:
                self.reasons.append(f"{obj.name} does not fit in {req.region.name}")
                return None
            return self._park(layout, squatters[0], f"{squatters[0].name} takes the room {obj.name} needs in "
                                                    f"{req.region.name}")
        spots = self._not_boxing_in(layout, obj, spots)
        spot = first_reachable(spots, lambda x, y: self._movable(layout, obj, x, y), self.params.spots.reach_tries)
        if spot is None:
            return None
        return Move(obj.id, f"the goal: {req.describe(layout)}", spot[0], spot[1], 0.0)

    def _not_boxing_in(self, layout: Layout, obj: Placed, spots: list[tuple[float, float]]) -> list[tuple[float, float]]:
        """``spots`` with those that keep the free-spot clearance from every object the goal
        still has to move first (one put closer may leave it too boxed in to grasp)."""
        to_move = {r.object_id for r in self.goal.unmet(layout)} - {obj.id}
        others = [layout[i].footprint() for i in to_move if i in layout]

        def clear(spot: tuple[float, float]) -> bool:
            fp = footprint(spot[0], spot[1], 0.0, obj.size[0], obj.size[1])
            return all(separation(fp, o) >= self.params.spots.clearance for o in others)

        return sorted(spots, key=lambda p: not clear(p))  # stable: nearest first within each group

    def _packing_corner(self, layout: Layout, obj: Placed, req: InRegion) -> tuple[float, float] | None:
        """Where in the region to put ``obj``: when more objects still have to go into the same
        region, the corner nearest to it (packed into a corner, the object leaves the rest of
        the region in one piece for the others); else None (the region's centre)."""
        more = [r for r in self.goal.unmet(layout)
                if isinstance(r, InRegion) and r.region == req.region and r.object_id != obj.id]
        if not more:
            return None
        corners = [(float(cx), float(cy)) for cx, cy in req.region.polygon()]
        return min(corners, key=lambda c: math.dist(c, (obj.x, obj.y)))

    def _wanted_in(self, obj: Placed, req: InRegion) -> bool:
        return any(isinstance(r, InRegion) and r.object_id == obj.id and r.region == req.region
                   for r in self.goal.requirements(self.start))

    def _park(self, layout: Layout, obj: Placed, why: str) -> Move | None:
        """Out of the way: the nearest free spot that keeps the goal's targets and regions clear."""
        if layout.above(obj):
            top = layout.above(obj)[0]
            return self._park(layout, top, f"{top.name} is on {obj.name}, which has to move")
        spots = free_spots(layout, obj, params=self.params.spots, keep_clear=self.keep_clear,
                           extra=self._targets(layout, obj))
        if not spots:
            self.reasons.append(f"there is no free room on the table to move {obj.name} out of the way")
            return None
        spot = first_reachable(spots, lambda x, y: self._movable(layout, obj, x, y), self.params.spots.reach_tries)
        if spot is None:
            return None
        return Move(obj.id, f"{why}: move it out of the way first", spot[0], spot[1], 0.0)

    def _targets(self, layout: Layout, mover: Placed) -> list[np.ndarray]:
        """Footprints of the goal's fixed targets for other objects (kept free)."""
        out = []
        for r in self.goal.requirements(layout):
            if isinstance(r, AtPose) and r.object_id != mover.id and r.object_id in layout:
                o = layout[r.object_id]
                out.append(footprint(r.x, r.y, o.yaw if r.yaw is None else r.yaw, o.size[0], o.size[1]))
        return out

    def _movable(self, layout: Layout, obj: Placed, x: float, y: float, on_id: str | None = None) -> bool:
        """Whether the engine can grasp ``obj`` and carry it to (x, y); records why not."""
        perceived = self.start.objects.get(obj.id)
        if obj.id != self.held and perceived is not None and (perceived.x, perceived.y, perceived.z) == (obj.x, obj.y, obj.z):
            crowding = self._moved_close(layout, obj)
            if crowding is not None:  # the engine checks grasps in the scene as it is now, not as planned
                self.reasons.append(f"{crowding.name} would stand too close to {obj.name} to grasp it")
                return False
            grasp = self.checks.pick(obj, layout)
            if not grasp.ok:
                self.reasons.append(grasp.reason)
                return False
        if perceived is not None and math.dist((perceived.x, perceived.y), (obj.x, obj.y)) < 1e-6:
            reach = self.checks.reach(obj, x, y, on_id)
            if not reach.ok:
                self.reasons.append(f"{obj.name} cannot be carried to ({x:.2f}, {y:.2f}): out of reach")
                return False
        return True

    def _moved_close(self, layout: Layout, obj: Placed) -> Placed | None:
        """An object the plan has put nearer to ``obj`` than the free-spot clearance, if any."""
        for o in layout.objects.values():
            before = self.start.objects.get(o.id)
            if o.id == obj.id or before is None or (before.x, before.y, before.z) == (o.x, o.y, o.z):
                continue
            if separation(o.footprint(), obj.footprint()) < self.params.spots.clearance:
                return o
        return None

    # -- the search ------------------------------------------------------------------------------

    def run(self, layout: Layout, depth: int) -> list[Move]:
        if not self.goal.unmet(layout):
            return []
        self.nodes += 1
        if depth >= self.params.max_moves or self.nodes > self.params.max_nodes:
            raise _Dead("the goal needs more moves than the planner searches")
        failure: _Dead | None = None
        for move in self.candidates(layout):
            try:
                return [move, *self.run(apply(layout, move), depth + 1)]
            except _Dead as e:
                failure = failure or e
        if failure is not None:
            raise failure
        raise _Dead(self.why_none or (self.reasons[-1] if self.reasons else "no move brings the goal closer"))


def apply(layout: Layout, move: Move) -> Layout:
    """The layout after a move (the object where the move puts it)."""
    obj = layout[move.object_id]
    if move.on_id is not None:
        base = layout[move.on_id]
        return layout.with_object(obj.moved(base.x, base.y, base.top + obj.size[2] / 2, base.yaw))
    return layout.with_object(obj.moved(move.x, move.y, layout.table_z + obj.size[2] / 2, move.yaw))


def _steps(moves: list[Move], start: Layout, held: str | None, arms: dict[str, str | None]) -> tuple[list[Step], list[Layout]]:
    steps: list[Step] = []
    layouts: list[Layout] = []
    layout = start
    for move in moves:
        name = layout.name(move.object_id)
        arm = arms.get(move.object_id)
        if move.object_id != held:
            steps.append(Step("pick", {"id": move.object_id}, arm, move.object_id, move.reason))
            layouts.append(layout)
        held = None
        layout = apply(layout, move)
        after = layout[move.object_id]
        if move.on_id is not None:
            steps.append(Step("stack", {"on_id": move.on_id, "orientation": 0}, arm, move.object_id,
                              f"{name} onto {layout.name(move.on_id)}", after))
        else:
            steps.append(Step("place", {"x": round(move.x, 4), "y": round(move.y, 4), "yaw": round(move.yaw, 4)},
                              arm, move.object_id, f"{name} to ({move.x:.2f}, {move.y:.2f})", after))
        layouts.append(layout)
    return steps, layouts


def _keep_clear(goal: Goal, layout: Layout) -> list[np.ndarray]:
    zones = []
    for r in goal.requirements(layout):
        if isinstance(r, (InRegion, OutOfRegion)):
            zones.append(r.region.polygon())
    return zones


def plan(layout: Layout, goal: Goal, checks: Checks, *, held: Placed | None = None,
         params: PlannerParams | None = None, known: Layout | None = None) -> Plan:
    """A sequence of engine actions that reaches ``goal`` from ``layout``, or why there is none.

    Args:
        layout: what is perceived now (the held object, if any, is not in it).
        goal: the goal (see sati.tasks.goals).
        checks: the engine's feasibility checks (cached between calls).
        held: the object in the hand (its last perceived pose), if any.
        params: planner settings (defaults when None).
        known: a layout seen before, to name objects the goal names that are not seen now.

    Returns:
        A Plan; ``feasible`` False with the reason in plain words when the goal cannot be reached.
    """
    params = params or PlannerParams()
    before = checks.calls
    missing = [i for i in goal.object_ids() if i not in layout and (held is None or held.id != i)]
    if missing:
        named = [known.name(i) if known is not None and i in known else i for i in missing]
        return Plan((), False, f"the goal names {', '.join(named)}, which is not on the table", layout)
    # the held object is in the air: every object the goal names is in the layout searched
    start = layout if held is None else layout.with_object(held.moved(held.x, held.y, layout.table_z + 1.0, held.yaw))
    search = _Search(goal, checks, params, start, held.id if held else None, _keep_clear(goal, start))
    first: list[Move] = []
    if held is not None:
        in_goal = [m for m in search.candidates(start) if m.object_id == held.id]
        move = in_goal[0] if in_goal else search._park(start, start[held.id], f"{held.name} is in the hand")
        if move is None:
            return Plan((), False, search.reasons[-1] if search.reasons else f"{held.name} cannot be put down",
                        layout, checks=checks.calls - before)
        first = [move]
        start = apply(start, move)
    try:
        moves = first + search.run(start, len(first))
    except _Dead as e:
        return Plan((), False, f"the goal cannot be reached: {e.reason}", layout, checks=checks.calls - before)
    arms = {m.object_id: _arm_of(checks, layout, m.object_id) for m in moves}
    steps, layouts = _steps(moves, layout if held is None else layout.with_object(held), held.id if held else None, arms)
    summary = "the goal holds already" if not steps else f"{len(steps)} steps"
    return Plan(tuple(steps), True, summary, layout, tuple(layouts), checks.calls - before)


def _arm_of(checks: Checks, layout: Layout, object_id: str) -> str | None:
    if object_id not in layout:
        return None
    return checks.pick(layout[object_id], layout).arm

