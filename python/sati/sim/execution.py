"""The step loop of trajectory execution (internal to :mod:`sati.sim`)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from sati.sim.trajectory import ExecutionResult, JointTrajectory

if TYPE_CHECKING:
    from sati.sim.simulation import Simulation


class TrajectoryRun:
    """One run of :meth:`Simulation.execute`: the step loop, interruption and the result.

    Internal to the package: it drives the simulation's private stepping API.
    """

    def __init__(self, sim: Simulation, traj: JointTrajectory, stop_event, should_continue,
                 on_progress) -> None:  # fmt: skip
        self.sim, self.traj = sim, traj
        self.stop_event, self.should_continue, self.on_progress = (
            stop_event, should_continue, on_progress,
        )  # fmt: skip
        self.max_error = 0.0

    def run(self) -> ExecutionResult:
        sim, traj, ctl = self.sim, self.traj, self.sim.params.control
        dt = sim.params.time_step
        wall0, sim0 = time.monotonic(), sim.time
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
            sim._pace(wall0, sim0)
        goal = traj.positions[-1]
        for _ in range(int(ctl.settle_timeout / dt)):
            with sim._lock:
                err = np.max(np.abs(sim.robot.positions(names) - goal))
            if err < ctl.settle_tolerance:
                return self._finish("succeeded", traj.duration, wall0, sim0)
            if self._stopped():
                return self._finish("interrupted", traj.duration, wall0, sim0)
            with sim._lock:
                sim._step()
            sim._pace(wall0, sim0)
        return self._finish("not_settled", traj.duration, wall0, sim0)

    def _stopped(self) -> bool:
        return self.sim._stopped(self.stop_event, self.should_continue, self.sim._interrupt)

    def _step_to(self, names: list[str], t: float) -> None:
        sim = self.sim
        q, qd = self.traj.sample(t)
        with sim._lock:
            measured = sim.robot.positions(names)
            self.max_error = max(self.max_error, float(np.max(np.abs(measured - q))))
            sim._targets.update(zip(names, q.tolist()))
            sim._step(dict(zip(names, qd.tolist())))

    def _finish(self, status: str, t: float, wall0: float, sim0: float) -> ExecutionResult:
        sim, names = self.sim, list(self.traj.joint_names)
        with sim._lock:
            if status == "interrupted":
                # Hold where the arm is now, not where the trajectory was heading.
                sim._targets.update(zip(names, sim.robot.positions(names).tolist()))
                sim._step()
            final = dict(zip(names, sim.robot.positions(names).tolist()))
        progress = min(1.0, t / self.traj.duration) if self.traj.duration > 0 else 1.0
        if self.on_progress is not None and status != "interrupted":
            self.on_progress(1.0)
        return ExecutionResult(status, progress, sim.time - sim0, time.monotonic() - wall0,
                               final, self.max_error)  # fmt: skip
