"""The step loop of trajectory execution, driven through the :class:`Stepper` (internal to
:mod:`sati.sim`; :meth:`Simulation.execute` is the public entry)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from sati.sim.robot import RobotModel
from sati.sim.stepper import ContinueCallback, Stepper
from sati.sim.trajectory import ExecutionResult, JointTrajectory

ProgressCallback = Callable[[float], None]


class TrajectoryRun:
    """One run of a joint trajectory: the step loop, interruption and the result."""

    def __init__(
        self,
        stepper: Stepper,
        robot: RobotModel,
        traj: JointTrajectory,
        *,
        stop_event: threading.Event | None = None,
        should_continue: ContinueCallback | None = None,
        on_progress: ProgressCallback | None = None,
    ) -> None:
        """Args: the stepper of the world, the robot it drives, the checked trajectory and
        the stop and progress callbacks of :meth:`Simulation.execute`."""
        self.stepper, self.robot, self.traj = stepper, robot, traj
        self.stop_event, self.should_continue, self.on_progress = (
            stop_event, should_continue, on_progress,
        )  # fmt: skip
        self.max_error = 0.0

    def run(self) -> ExecutionResult:
        """Steps along the trajectory, then waits for the joints to settle.

        Returns:
            ``"succeeded"``, ``"interrupted"`` or ``"not_settled"`` with the final positions.
        """
        stepper, traj, ctl = self.stepper, self.traj, self.stepper.params.control
        dt = stepper.params.time_step
        wall0, sim0 = time.monotonic(), stepper.time
        names = list(traj.joint_names)
        steps = int(np.ceil(traj.duration / dt))
        next_report = 0.0
        for k in range(1, steps + 1):
            if self._stopped():
                return self._finish("interrupted", (k - 1) * dt, wall0, sim0)
            t = min(k * dt, traj.duration)
            self._step_to(names, t)
            if self.on_progress is not None and t >= next_report:
                self.on_progress(t / traj.duration)
                next_report = t + ctl.progress_interval
            stepper.pace(wall0, sim0)
        goal = traj.positions[-1]
        for _ in range(int(ctl.settle_timeout / dt)):
            with stepper.lock:
                err = np.max(np.abs(self.robot.positions(names) - goal))
            if err < ctl.settle_tolerance:
                return self._finish("succeeded", traj.duration, wall0, sim0)
            if self._stopped():
                return self._finish("interrupted", traj.duration, wall0, sim0)
            stepper.step()
            stepper.pace(wall0, sim0)
        return self._finish("not_settled", traj.duration, wall0, sim0)

    def _stopped(self) -> bool:
        return self.stepper.should_stop(self.stop_event, self.should_continue)

    def _step_to(self, names: list[str], t: float) -> None:
        q, qd = self.traj.sample(t)
        with self.stepper.lock:
            measured = self.robot.positions(names)
            self.max_error = max(self.max_error, float(np.max(np.abs(measured - q))))
            self.stepper.command(dict(zip(names, q.tolist())))
            self.stepper.step(dict(zip(names, qd.tolist())))

    def _finish(self, status: str, t: float, wall0: float, sim0: float) -> ExecutionResult:
        names = list(self.traj.joint_names)
        with self.stepper.lock:
            if status == "interrupted":
                # Hold where the arm is now, not where the trajectory was heading.
                self.stepper.hold_measured(names)
                self.stepper.step()
            final = dict(zip(names, self.robot.positions(names).tolist()))
        progress = min(1.0, t / self.traj.duration) if self.traj.duration > 0 else 1.0
        if self.on_progress is not None and status != "interrupted":
            self.on_progress(1.0)
        return ExecutionResult(status, progress, self.stepper.time - sim0,
                               time.monotonic() - wall0, final, self.max_error)  # fmt: skip
