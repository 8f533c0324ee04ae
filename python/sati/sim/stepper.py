"""The physics stepper: the one owner of the pybullet client, the lock and the simulated clock.

:class:`~sati.sim.Simulation` and the trajectory run (:mod:`sati.sim.execution`) both step
the world through it, so neither reaches into the other: the stepper holds the joint
commands every step applies, the flag that allows one motion at a time and the interrupt
request, and paces simulated time against the wall clock when asked to.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence

import pybullet

from sati.sim.params import SimParams
from sati.sim.robot import RobotModel

ContinueCallback = Callable[[], bool]


class Stepper:
    """One pybullet world's client, lock, clock and joint commands.

    Every method that touches pybullet takes :attr:`lock` (re-entrant), so a caller may hold
    it across several calls to make them one atomic step. Thread-safe.
    """

    def __init__(self, params: SimParams, *, headless: bool = True) -> None:
        """Connects to pybullet and sets up the physics.

        Args:
            params: time step, gravity, solver, pacing and control settings.
            headless: True connects DIRECT (no window); False opens the GUI, paced at real
                time unless ``params.realtime`` says otherwise.

        Raises:
            RuntimeError: pybullet cannot connect (e.g. GUI without a display).
        """
        self.params = params
        self.lock = threading.RLock()
        self._client = pybullet.connect(pybullet.DIRECT if headless else pybullet.GUI)
        if self._client < 0:
            raise RuntimeError("pybullet could not connect (no display for the GUI?)")
        self._realtime = params.realtime or (None if headless else 1.0)
        self._time = 0.0
        self._interrupt = threading.Event()
        self._moving = False
        self._robot: RobotModel | None = None
        self._targets: dict[str, float] = {}
        self._configure_physics()

    # -- lifetime --------------------------------------------------------------------------

    @property
    def client(self) -> int:
        """The pybullet physics client id; -1 once closed."""
        return self._client

    @property
    def time(self) -> float:
        """Simulated seconds since construction."""
        return self._time

    def close(self) -> None:
        """Disconnects pybullet. Idempotent."""
        with self.lock:
            if self._client >= 0:
                pybullet.disconnect(physicsClientId=self._client)
                self._client = -1

    # -- joint commands --------------------------------------------------------------------

    def drive(self, robot: RobotModel) -> None:
        """Makes every later step command ``robot``'s joints (see :meth:`command`)."""
        with self.lock:
            self._robot = robot
            self._targets = {}

    def command(self, targets: Mapping[str, float]) -> None:
        """Sets the position each named joint is held at from the next step on (rad; m)."""
        with self.lock:
            self._targets.update({k: float(v) for k, v in targets.items()})

    def hold_measured(self, joints: Sequence[str]) -> None:
        """Holds ``joints`` where they are now (measured), not where they were heading."""
        robot = self._driven()
        with self.lock:
            self.command(dict(zip(joints, robot.positions(list(joints)).tolist())))

    def commanded(self) -> dict[str, float]:
        """A copy of the current joint commands, by joint name."""
        with self.lock:
            return dict(self._targets)

    # -- stepping --------------------------------------------------------------------------

    def step(self, velocities: Mapping[str, float] | None = None) -> None:
        """Applies the joint commands (with ``velocities`` as feed-forward, rad/s) and
        advances the physics one ``time_step``."""
        with self.lock:
            self._apply(velocities or {})
            pybullet.stepSimulation(physicsClientId=self._client)
            self._time += self.params.time_step

    def run(self, duration: float) -> None:
        """Steps for ``duration`` simulated seconds (rounded to whole steps)."""
        with self.lock:
            for _ in range(max(0, round(duration / self.params.time_step))):
                self.step()

    def pace(self, wall_start: float, sim_start: float) -> None:
        """Sleeps while the simulated time since ``sim_start`` runs ahead of the wall time
        since ``wall_start`` (``time.monotonic()``) times the real-time factor; no-op when
        running as fast as possible."""
        if self._realtime:
            ahead = (self._time - sim_start) / self._realtime - (time.monotonic() - wall_start)
            if ahead > 0:
                time.sleep(ahead)

    # -- motions ---------------------------------------------------------------------------

    @property
    def moving(self) -> bool:
        """True while a trajectory or gripper motion runs."""
        return self._moving

    @contextlib.contextmanager
    def motion(self) -> Iterator[None]:
        """Marks a trajectory or gripper motion as running and clears an old interrupt.

        Raises:
            RuntimeError: another motion is running (one at a time).
        """
        with self.lock:
            if self._moving:
                raise RuntimeError("another trajectory or gripper motion is running")
            self._moving = True
            self._interrupt.clear()
        try:
            yield
        finally:
            self._moving = False

    def interrupt(self) -> None:
        """Asks the motion running now to stop (from any thread)."""
        self._interrupt.set()

    def should_stop(
        self,
        stop_event: threading.Event | None = None,
        should_continue: ContinueCallback | None = None,
    ) -> bool:
        """True when the running motion must stop: :meth:`interrupt` was called, the
        ``stop_event`` is set, or ``should_continue()`` returns False."""
        if self._interrupt.is_set() or (stop_event is not None and stop_event.is_set()):
            return True
        return should_continue is not None and not should_continue()

    # -- internal --------------------------------------------------------------------------

    def _driven(self) -> RobotModel:
        if self._robot is None:
            raise RuntimeError("the stepper drives no robot yet (call drive(robot) first)")
        return self._robot

    def _configure_physics(self) -> None:
        c, p = self._client, self.params
        pybullet.setGravity(0, 0, -p.gravity, physicsClientId=c)
        pybullet.setTimeStep(p.time_step, physicsClientId=c)
        pybullet.setPhysicsEngineParameter(
            numSolverIterations=p.solver_iterations,
            solverResidualThreshold=p.solver_residual,
            physicsClientId=c,
        )

    def _apply(self, velocities: Mapping[str, float]) -> None:
        if self._robot is None or not self._targets:
            return
        robot, ctl = self._robot, self.params.control
        names = list(self._targets)
        forces = [
            self.params.gripper.force if "finger" in n else robot.limits(n).effort for n in names
        ]
        pybullet.setJointMotorControlArray(
            robot.body_id,
            [robot.joint_index(n) for n in names],
            pybullet.POSITION_CONTROL,
            targetPositions=[self._targets[n] for n in names],
            targetVelocities=[velocities.get(n, 0.0) for n in names],
            forces=forces,
            positionGains=[ctl.position_gain] * len(names),
            velocityGains=[ctl.velocity_gain] * len(names),
            physicsClientId=self._client,
        )
