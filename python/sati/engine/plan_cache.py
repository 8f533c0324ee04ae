"""Plan-keeping: the plan behind a feasibility verdict, kept so that Confirm runs what was checked.

The GUI asks "can this be done?" before the operator confirms. The verdict is honest only when
it comes from the planning the action will run, so :class:`PlanKeeper` sits on the motion
planner as its observer (``MotionPlanner.observer``), which sees every pose plan, checked IK and
blocker query:

* while a verdict is made it *records* the joint-space plans computed (the action's first
  motion) and the goal of the last planning request that failed;
* when the operator confirms that verdict and nothing changed since (:class:`Fingerprint`: the
  engine state, the held object, every known object's pose, the arm's joints), it *serves* the
  kept trajectory to the action's first matching planning request instead of planning anew;
* it keeps the collision pairs the planner reports (robot part, obstacle), so a refusal or a
  failure can name them as structured data (``[{"a": robot link, "b": obstacle}]``).
"""

from __future__ import annotations

import itertools
import math
import re
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from sati.engine.poses import Pose

#: Object poses within this (m) and yaw within this (rad) count as unchanged.
POSITION_TOLERANCE = 0.003
YAW_TOLERANCE = 0.03
#: Joint positions within this (rad) count as unchanged (the arm resting under its controller).
JOINT_TOLERANCE = 0.003
#: Kept plans (the oldest is forgotten first).
LIMIT = 16
#: The core names a collision object "object 'obj-8'"; the pair keeps the id.
_QUOTED = re.compile(r"^object '([^']+)'$")


@dataclass(frozen=True)
class Fingerprint:
    """What a verdict depended on: the engine state, the held object, objects, joints."""

    state: str
    held: str | None
    objects: dict[str, tuple[float, float, float, float]]  #: id -> (x, y, z, yaw)
    joints: dict[str, float]

    def differs(self, other: Fingerprint) -> str | None:
        """None when ``other`` is the same world within the tolerances, else what changed (words)."""
        if (self.state, self.held) != (other.state, other.held):
            return "the robot's state changed"
        if self.objects.keys() != other.objects.keys():
            return "the objects on the table changed"
        for oid, (x, y, z, yaw) in self.objects.items():
            ox, oy, oz, oyaw = other.objects[oid]
            turned = abs(math.remainder(yaw - oyaw, 2 * math.pi))
            if not (math.dist((x, y, z), (ox, oy, oz)) <= POSITION_TOLERANCE and turned <= YAW_TOLERANCE):
                return "an object moved"
        if not all(abs(self.joints.get(k, math.inf) - v) <= JOINT_TOLERANCE for k, v in other.joints.items()):
            return "the arm moved"
        return None


@dataclass(frozen=True)
class PlannedMotion:
    """One recorded joint-space plan: the request and its trajectory."""

    side: str
    goal: Pose
    start: dict[str, float]
    trajectory: Any

    def answers(self, side: str, goal: Pose, start: dict[str, float]) -> bool:
        """Whether this plan is the answer to that planning request."""
        if side != self.side or math.dist(goal.position, self.goal.position) > 1e-4:
            return False
        if abs(sum(a * b for a, b in zip(goal.orientation, self.goal.orientation))) < 1 - 1e-6:
            return False
        return all(abs(start.get(k, math.inf) - v) <= JOINT_TOLERANCE for k, v in self.start.items())


@dataclass(frozen=True)
class KeptPlan:
    """A verdict with the plan it was made from."""

    id: str
    action: str
    args: dict[str, Any]
    ok: bool
    reason: str
    fingerprint: Fingerprint
    motions: tuple[PlannedMotion, ...] = ()
    collisions: tuple[dict[str, str], ...] = ()


@dataclass(frozen=True)
class Verdict:
    """The answer to "can this be done now?", with the id to confirm it by."""

    ok: bool
    reason: str
    plan_id: str | None = None
    collisions: tuple[dict[str, str], ...] = field(default_factory=tuple)


@dataclass
class _Recording:
    motions: list[PlannedMotion] = field(default_factory=list)
    failed: tuple[str, Pose, dict[str, float]] | None = None


class PlanKeeper:
    """Records, keeps and serves plans of one motion planner (installed on it at construction)."""

    def __init__(self, motion: Any, *, limit: int = LIMIT) -> None:
        self._motion = motion
        motion.observer = self
        self._limit = limit
        self._kept: OrderedDict[str, KeptPlan] = OrderedDict()
        self._ids = itertools.count(1)
        self._recording: _Recording | None = None
        self._serving: list[PlannedMotion] = []
        self._collisions: list[dict[str, str]] = []
        self._lock = threading.Lock()
        #: Kept trajectories handed to an action instead of a new plan (for tests and the log).
        self.served = 0
        #: The id of the verdict the last confirmed action was served from.
        self.served_plan: str | None = None

    # -- verdicts -------------------------------------------------------------------------------

    @contextmanager
    def recording(self) -> Iterator[_Recording]:
        """Records the plans and the last failed planning goal made inside the block."""
        rec = _Recording()
        self._recording = rec
        try:
            yield rec
        finally:
            self._recording = None

    def keep(self, action: str, args: dict[str, Any], ok: bool, reason: str, fingerprint: Fingerprint,
             rec: _Recording, collisions: tuple[dict[str, str], ...]) -> KeptPlan:
        """Keeps a verdict and its recorded plans; returns it with its new id."""
        plan = KeptPlan(f"plan-{next(self._ids)}", action, dict(args), ok, reason, fingerprint,
                        tuple(rec.motions), collisions)
        with self._lock:
            self._kept[plan.id] = plan
            while len(self._kept) > self._limit:
                self._kept.popitem(last=False)
        return plan

    def get(self, plan_id: str) -> KeptPlan | None:
        """The kept verdict, or None when unknown or forgotten."""
        with self._lock:
            return self._kept.get(plan_id)

    def forget(self) -> None:
        """Forgets every kept verdict (after an action: the world changed)."""
        with self._lock:
            self._kept.clear()

    def blocking_pairs(self, rec: _Recording) -> tuple[dict[str, str], ...]:
        """The collisions at the goal of the last failed planning request made while recording."""
        if rec.failed is None:
            return ()
        side, goal, start = rec.failed
        try:
            self._motion.blockers(side, goal, start)  # reported back through blockers(pairs)
        except Exception:  # noqa: BLE001 -- only for highlighting
            return ()
        return self.collisions()

    # -- serving ---------------------------------------------------------------------------------

    def serve(self, plan: KeptPlan) -> None:
        """The next planning requests that the kept motions answer get them, once each."""
        self._serving = list(plan.motions)
        self._collisions = []
        self.served_plan = plan.id

    def stop_serving(self) -> None:
        """Back to planning every request (after the confirmed action)."""
        self._serving = []

    def collisions(self) -> tuple[dict[str, str], ...]:
        """The collision pairs last reported by the planner, robot part first."""
        return tuple(self._collisions)

    def note_collisions(self, pairs: tuple[dict[str, str], ...]) -> None:
        """Makes ``pairs`` the last reported collisions (a kept verdict's, when it is refused)."""
        self._collisions = list(pairs)

    def clear_collisions(self) -> None:
        """Forgets the collision pairs (at the start of an action or a verdict)."""
        self._collisions = []

    # -- the planner's observer (motion.PlanObserver) -------------------------------------------

    def plan_to_pose(self, side: str, pose: Pose, start: dict[str, float],
                     plan: Callable[[], Any]) -> Any:
        """A kept trajectory that answers this request while serving; else ``plan()``, recorded."""
        for kept in self._serving:
            if kept.answers(side, pose, start):
                self._serving.remove(kept)
                self.served += 1
                return kept.trajectory
        return self._record(plan, side, pose, start, keep=True)

    def ik(self, side: str, pose: Pose, start: dict[str, float], solve: Callable[[], Any]) -> Any:
        """``solve()``; its failure recorded as the verdict's failed goal."""
        return self._record(solve, side, pose, start, keep=False)

    def blockers(self, pairs: list[str]) -> None:
        """Keeps the collision pairs the planner found, as structured pairs."""
        self._collisions = [structured(p) for p in pairs]

    def _record(self, call: Callable[[], Any], side: str, pose: Pose, start: dict[str, float], *,
                keep: bool) -> Any:
        rec = self._recording
        try:
            result = call()
        except Exception:
            if rec is not None:
                rec.failed = (side, pose, dict(start))
            raise
        if rec is not None and keep:
            rec.motions.append(PlannedMotion(side, pose, dict(start), result))
        return result


def structured(pair: str) -> dict[str, str]:
    """``"a / b"`` as ``{"a": robot part, "b": obstacle}`` (a robot link first when there is one)."""
    a, _, b = (_QUOTED.sub(r"\1", p.strip()) for p in pair.partition(" / "))
    if _is_robot(b) and not _is_robot(a):
        a, b = b, a
    return {"a": a, "b": b}


def hit_words(collisions: tuple[dict[str, str], ...], name_of: Callable[[str], str | None]) -> str:
    """"it would hit cyan box and the table" for the obstacles of ``collisions`` ("" if none)."""
    names = []
    for pair in collisions:
        b = pair.get("b", "")
        name = "the table" if b == "table" else (f"the {b.split('_')[0]} arm" if _is_robot(b) else name_of(b))
        if name and name not in names:
            names.append(name)
    return f"it would hit {' and '.join(names)}" if names else ""


def _is_robot(name: str) -> bool:
    return name.startswith(("left_", "right_"))
