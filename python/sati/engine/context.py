"""What an action needs while it runs: the robot, the planner, the world model, and the means
to report progress and to stop."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sati.engine.errors import ActionFailed, Interrupted
from sati.engine.interfaces import Camera, Robot
from sati.engine.motion import MotionPlanner, PlanningFailed
from sati.engine.params import EngineParams
from sati.engine.plan_cache import structured
from sati.engine.poses import Pose
from sati.engine.world_model import WorldModel

#: Tries of opening a gripper before a release counts as failed (each up to the gripper's timeout).
OPEN_ATTEMPTS = 4
#: Shares of a retreat tried in turn when the arm cannot go the whole way straight.
RETREAT_SHARES = (0.5, 0.25)


@dataclass
class Timings:
    """Seconds spent per kind of work during one action."""

    perceive_s: float = 0.0
    plan_s: float = 0.0
    execute_s: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return {"perceive_s": self.perceive_s, "plan_s": self.plan_s, "execute_s": self.execute_s}


class ActionContext:
    """The services an action uses. One per running action."""

    def __init__(
        self,
        *,
        robot: Robot,
        camera: Camera,
        motion: MotionPlanner,
        world: WorldModel,
        params: EngineParams,
        stop: threading.Event,
        core_alive: Callable[[], bool],
        report: Callable[[str, float], None],
        log: Callable[[str, str], None],
        rng: np.random.Generator,
    ) -> None:
        self.robot = robot
        self.camera = camera
        self.motion = motion
        self.world = world
        self.params = params
        self.stop = stop
        self.core_alive = core_alive
        self._report = report
        self.log = log
        self.rng = rng
        self.timings = Timings()
        self.attempts = 0
        self.phase = ""
        self._phases: list[str] = []
        self._phase_index = 0

    # -- progress ------------------------------------------------------------------------------

    def plan_phases(self, phases: list[str]) -> None:
        """Declares the phases of the action, for the progress fraction."""
        self._phases = phases
        self._phase_index = 0

    def begin(self, phase: str) -> None:
        """Starts a phase (its name is shown to the operator)."""
        self.check_stop()
        self.phase = phase
        if phase in self._phases:
            self._phase_index = self._phases.index(phase)
        self._report(phase, self._phase_index / max(len(self._phases), 1))

    def _within_phase(self, fraction: float) -> None:
        n = max(len(self._phases), 1)
        self._report(self.phase, min((self._phase_index + fraction) / n, 1.0))

    def check_stop(self) -> None:
        """Raises Interrupted when the operator asked to stop."""
        if self.stop.is_set():
            raise Interrupted()

    # -- motion --------------------------------------------------------------------------------

    def joint_state(self) -> dict[str, float]:
        return self.robot.joint_state()

    def execute(self, trajectory: Any, *, contact: bool = False) -> None:
        """Runs a planned trajectory on the robot; raises Interrupted when stopped.

        Args:
            contact: the motion pushes against something, so the arm may not settle exactly
                on the last waypoint; that is then logged, not a failure.
        """
        import time

        self.check_stop()
        start = time.monotonic()
        result = self.robot.execute(
            trajectory, stop_event=self.stop, should_continue=self.core_alive, on_progress=self._within_phase
        )
        self.timings.execute_s += time.monotonic() - start
        if result.status == "interrupted":
            if not self.core_alive():
                from sati.errors import CoreDied

                raise CoreDied("sati-core died during the motion; the robot stopped")
            raise Interrupted()
        if result.status == "not_settled" and contact:
            self.log("debug", f"the arm stopped {result.max_tracking_error * 1000:.0f} mrad short while pushing")
            return
        if not result.ok:
            self.log("debug", f"execution ended {result.status}, tracking error {result.max_tracking_error:.4f} rad")
            raise ActionFailed("execution_failed", "the arm could not follow the planned motion: something "
                                                   "held it back")

    def _timed_plan(self, fn: Callable[[], Any]) -> Any:
        import time

        start = time.monotonic()
        try:
            return fn()
        finally:
            self.timings.plan_s += time.monotonic() - start

    def move_to(self, side: str, goal: Pose, *, what: str, symmetric: bool = True) -> None:
        """Joint-space motion of ``side``'s hand to ``goal``, with the paper's retries (see
        :meth:`plan_to`), then executed.

        Raises:
            ActionFailed: no attempt found a plan (the message says why, in words).
        """
        self.execute(self.plan_to(side, goal, what=what, symmetric=symmetric))

    def plan_to(self, side: str, goal: Pose, *, what: str, symmetric: bool = True) -> Any:
        """A joint-space plan of ``side``'s hand to ``goal``, not executed. When planning fails,
        the goal is disturbed a little and planning tried again (the paper's recovery).

        Args:
            what: the goal in words, for error messages ("above red box").
            symmetric: the hand may also be turned by pi about its axis (parallel gripper).

        Raises:
            ActionFailed: no attempt found a plan (the message says why, in words).
        """
        retry = self.params.retry
        last: PlanningFailed | None = None
        for attempt in range(retry.attempts):
            self.check_stop()
            self.attempts += 1
            target = goal if attempt == 0 else self._disturbed(goal)
            try:
                trajectory = self._timed_plan(
                    lambda target=target: self.motion.plan_to_pose(
                        side, target, self.joint_state(), symmetric=symmetric, timeout=self.params.plan_timeout))
            except PlanningFailed as e:
                last = e
                if e.code == "unreachable":
                    break  # beyond the arm's reach: disturbing by a centimetre will not help
                self.log("debug", f"planning {what} with the {side} arm: {e.code}: {e.message}")
                self.log("info", f"planning {what} with the {side} arm failed ({plain(e.code)}); retrying "
                                 "with a disturbance")
                continue
            return trajectory
        assert last is not None
        self.log("debug", f"planning {what} with the {side} arm: {last.code}: {last.message}")
        raise ActionFailed(last.code, f"cannot move the {side} hand {what}: {plain(last.code)}"
                                      f"{self._hitting(side, goal)}")

    def _hitting(self, side: str, pose: Pose) -> str:
        """", it would hit the yellow box" when that can be told, else ""."""
        names = self.blocking_names(side, pose)
        return f"; it would hit {' and '.join(names)}" if names else ""

    def blocking_names(self, side: str, pose: Pose) -> list[str]:
        """What the arm would hit with its hand at ``pose``, in the operator's words."""
        try:
            pairs = self.motion.blockers(side, pose, self.joint_state())
        except Exception:  # noqa: BLE001 -- only for the message
            return []
        self.log("debug", f"collisions with the {side} hand at the goal: {', '.join(pairs) or 'none'}")
        names = set()
        held = self.world.held
        for pair in pairs:
            for part in structured(pair).values():  # "object 'obj-7'" / "attached 'obj-1'" unquoted
                if held is not None and part == held.id:
                    continue  # the held object: what it hits is the other part
                if part == "table":
                    names.add("the table")
                elif part.startswith("obj-"):
                    try:
                        names.add(self.world.get(part).name)
                    except KeyError:
                        pass
                elif part.startswith(("left", "right")) and not part.startswith(side):
                    names.add(f"the {part.split('_')[0]} arm")
        return sorted(names)

    def _disturbed(self, goal: Pose) -> Pose:
        r = self.params.retry
        dx, dy, dz = self.rng.uniform(-r.position, r.position, size=3)
        dyaw = float(self.rng.uniform(-r.yaw, r.yaw))
        turn = Pose.from_xyz_rpy(0, 0, 0, 0, 0, dyaw)
        moved = Pose(goal.position, (turn * Pose((0, 0, 0), goal.orientation)).orientation)
        return moved.translated(float(dx), float(dy), float(abs(dz)))

    def move_line(self, side: str, waypoints: list[Pose], *, what: str, collisions: bool = True,
                  contact: bool = False) -> None:
        """Straight-line motion of ``side``'s hand through ``waypoints``.

        Raises:
            ActionFailed: less than ``min_cartesian_fraction`` of the path is feasible.
        """
        self.check_stop()
        try:
            trajectory, fraction = self._timed_plan(
                lambda: self.motion.plan_line(side, self.joint_state(), waypoints, collisions=collisions))
        except PlanningFailed as e:
            self.log("debug", f"straight line {what}, {side} hand: {e.code}: {e.message}")
            raise ActionFailed(e.code, f"the {side} hand cannot move straight {what}: {plain(e.code)}") from e
        if fraction < self.params.min_cartesian_fraction:
            self.log("debug", f"straight line {what}, {side} hand: {fraction:.0%} of the path is feasible")
            names = self.blocking_names(side, waypoints[-1]) if collisions else []
            why = f": it would hit {' and '.join(names)}" if names else ": the way is blocked or out of reach"
            raise ActionFailed("blocked", f"the {side} hand cannot move straight {what}{why}")
        self.execute(trajectory, contact=contact)

    def line_is_free(self, side: str, start: dict[str, float], waypoints: list[Pose]) -> bool:
        """Whether a straight-line motion from a (planned) state is feasible, without moving."""
        try:
            _, fraction = self._timed_plan(lambda: self.motion.plan_line(side, start, waypoints))
        except PlanningFailed:
            return False
        return fraction >= self.params.min_cartesian_fraction

    def retreat(self, side: str, waypoints: list[Pose], *, what: str) -> None:
        """The straight-line motion away from a finished contact (after a push or a release),
        then ready. The action's work is done by then: when the whole straight line is not
        feasible, half or a quarter of it is gone, else none, and the arm plans to ready from
        where it is (with the boxes at their true size if the padded scene calls the start a
        collision)."""
        try:
            self.move_line(side, waypoints, what=what, collisions=False, contact=True)
        except ActionFailed as e:
            # As much of the way as the arm reaches straight: part of it clears the fingers.
            start = np.asarray(self.hand_pose(side).position)
            goal = waypoints[-1]
            for share in RETREAT_SHARES:
                part = Pose(tuple(start + share * (np.asarray(goal.position) - start)), goal.orientation)
                try:
                    self.move_line(side, [part], what=what, collisions=False, contact=True)
                    self.log("debug", f"{e.message}; went {share:.0%} of the way")
                    break
                except ActionFailed:
                    continue
            else:
                self.log("info", f"{e.message}; planning straight to ready instead")
        self.go_ready(side, leaving_contact=True)

    def go_ready(self, side: str, *, leaving_contact: bool = False) -> None:
        """Joint-space motion of one arm to its ``ready`` state.

        Args:
            leaving_contact: the arm may start touching something (a held tool on the table,
                fingers at an object), which the padded scene calls a collision; then the
                plan is made again with the boxes at their true size.
        """
        try:
            self._go_ready(side)
        except ActionFailed as e:
            if not leaving_contact or e.code != "start_in_collision":
                raise
            with self.motion.padding_of(0.0):
                self._go_ready(side)

    def _go_ready(self, side: str) -> None:
        self.check_stop()
        try:
            trajectory = self._timed_plan(
                lambda: self.motion.plan_to_joints(side, self.robot.ready_positions(side), self.joint_state(),
                                                   timeout=self.params.plan_timeout))
        except PlanningFailed as e:
            self.log("debug", f"planning the {side} arm to ready: {e.code}: {e.message}")
            raise ActionFailed(e.code, f"cannot return the {side} arm to ready: {plain(e.code)}") from e
        self.execute(trajectory)

    def hand_pose(self, side: str) -> Pose:
        """The measured pose of ``side``'s tool frame."""
        position, orientation = self.robot.hand_pose(side)
        return Pose(tuple(position), tuple(orientation))

    def planned_hand_pose(self, side: str, state: dict[str, float]) -> Pose:
        """The pose of ``side``'s tool frame at a (planned) joint state, by the core's kinematics."""
        return self.motion.tool_pose(side, state)


    # -- gripper -------------------------------------------------------------------------------

    def close_gripper(self, side: str) -> bool:
        """Closes the fingers; True when both touch an object (the robot then holds it)."""
        self.check_stop()
        result = self.robot.close_gripper(side, stop_event=self.stop)
        if result.status == "interrupted":
            raise Interrupted()
        return result.status == "holding"

    def open_gripper(self, side: str) -> None:
        """Opens the fingers, and waits until they are open: a release must be finished before
        the hand moves away, or the object is carried off between half-open fingers. Open
        means fully open, or (when a neighbour stops a finger) at least ``release_gap`` wider
        than what the fingers held.

        Raises:
            ActionFailed("gripper_not_open"): the fingers did not open after ``OPEN_ATTEMPTS``
                tries (the hand does not move).
        """
        v = self.params.verify
        wanted = min(self.robot.open_width() - v.gripper_open, self.robot.gripper_width(side) + v.release_gap)
        for _ in range(OPEN_ATTEMPTS):
            self.check_stop()
            if self.robot.open_gripper(side, stop_event=self.stop).status == "interrupted":
                raise Interrupted()
            if self.robot.gripper_width(side) >= wanted:
                return
            self.log("debug", f"the {side} gripper is {self.robot.gripper_width(side) * 100:.1f} cm open; opening on")
        raise ActionFailed("gripper_not_open", f"the {side} gripper did not open fully "
                                               f"({self.robot.gripper_width(side) * 100:.1f} cm of "
                                               f"{self.robot.open_width() * 100:.1f} cm)")


#: Why no motion was found, in the operator's words, by the core's status code.
PLAIN_REASONS = {
    "unreachable": "it is out of reach",
    "goal_in_collision": "the hand would hit something there",
    "start_in_collision": "the arm is touching something where it starts",
    "timeout": "no collision-free motion was found in time",
}


def plain(code: str) -> str:
    """A planning status in plain words."""
    return PLAIN_REASONS.get(code, "no motion was found")


def end_state(start: dict[str, float], trajectory: Any) -> dict[str, float]:
    """The joint state at the end of a planned trajectory (the other joints as in ``start``)."""
    state = dict(start)
    state.update(zip(trajectory.joint_names, (float(v) for v in trajectory.positions[-1])))
    return state


def top_down(x: float, y: float, z: float, yaw: float) -> Pose:
    """A tool pose pointing straight down (tool z = -world z) with its x axis at ``yaw``."""
    return Pose.from_xyz_rpy(x, y, z, math.pi, 0.0, 0.0) if yaw == 0 else (
        Pose.from_xyz_rpy(x, y, z, 0.0, 0.0, yaw) * Pose.from_xyz_rpy(0, 0, 0, math.pi, 0.0, 0.0))

def aligned(pose: Pose, reference: Pose) -> Pose:
    """``pose`` or ``pose`` turned by pi about its tool axis, whichever is closer in orientation to
    ``reference``: after a symmetric (two-yaw) goal, the straight-line motion that follows must
    keep the hand's actual orientation."""
    turned = pose * Pose.from_xyz_rpy(0, 0, 0, 0, 0, math.pi)
    def gap(p: Pose) -> float:
        return abs(float(np.dot(p.orientation, reference.orientation)))
    return pose if gap(pose) >= gap(turned) else turned
