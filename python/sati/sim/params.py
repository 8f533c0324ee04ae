"""Settings of the simulation, with their defaults and units."""

from __future__ import annotations

from dataclasses import dataclass, field

from sati.sim.camera import CameraParams
from sati.sim.gripper import GripperParams


@dataclass(frozen=True)
class ControlParams:
    """Joint position control during trajectory execution.

    Attributes:
        position_gain: pybullet POSITION_CONTROL position gain (Kp, dimensionless).
        velocity_gain: pybullet velocity gain (Kd), applied to the trajectory's velocity.
        start_tolerance: a trajectory whose first waypoint is farther than this from the
            measured joint positions is refused (rad), as MoveIt does.
        settle_tolerance: the end is reached when every joint is this close (rad).
        settle_timeout: time allowed after the last waypoint to settle (s, simulated).
        progress_interval: simulated time between two progress callbacks (s).
    """

    position_gain: float = 0.3
    velocity_gain: float = 1.0
    start_tolerance: float = 0.05
    settle_tolerance: float = 0.005
    settle_timeout: float = 1.0
    progress_interval: float = 0.05


@dataclass(frozen=True)
class SimParams:
    """Everything the :class:`~sati.sim.Simulation` can be tuned by.

    Attributes:
        time_step: physics step (s).
        gravity: gravitational acceleration (m/s², pointing down -z).
        solver_iterations: constraint solver iterations per step (at most).
        solver_residual: the solver stops iterating below this residual; pybullet's default
            1e-7 makes resting contacts cost all iterations (5x slower) for no visible gain.
        settle_time: physics run after a reset so objects come to rest (s, simulated).
        self_collision: the two arms, and an arm and the torso or head, collide physically
            (links within one arm do not; see :class:`~sati.sim.robot.RobotModel`).
        realtime: None runs as fast as possible; a factor (1.0 = real time, 2.0 = twice as
            fast) paces the simulation against the wall clock. A GUI simulation defaults to
            1.0 when this is None.
        camera: the head camera.
        gripper: the grippers.
        control: joint position control.
    """

    time_step: float = 1.0 / 240.0
    gravity: float = 9.81
    solver_iterations: int = 100
    solver_residual: float = 1e-4
    settle_time: float = 0.3
    self_collision: bool = True
    realtime: float | None = None
    camera: CameraParams = field(default_factory=CameraParams)
    gripper: GripperParams = field(default_factory=GripperParams)
    control: ControlParams = field(default_factory=ControlParams)
