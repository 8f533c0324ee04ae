"""Joint trajectories as the simulation executes them, and the outcome of an execution."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class TrajectoryLike(Protocol):
    """Anything with ``joint_names`` (J), ``positions`` (N, J) and ``times`` (N) — e.g. the
    planner's ``sati.core`` trajectory — can be executed."""

    joint_names: Sequence[str]
    positions: np.ndarray
    times: np.ndarray


@dataclass(frozen=True)
class JointTrajectory:
    """Timed joint waypoints, linearly interpolated between them.

    Attributes:
        joint_names: the J joints, in column order.
        positions: (N, J) joint positions (rad, m for fingers).
        times: (N,) seconds from the start, starting at 0, non-decreasing (a repeated time
            is a zero-length segment, skipped).
    """

    joint_names: tuple[str, ...]
    positions: np.ndarray
    times: np.ndarray

    @classmethod
    def from_any(cls, traj: TrajectoryLike) -> JointTrajectory:
        """Copies and checks any trajectory-like value.

        Raises:
            ValueError: shapes disagree, fewer than one waypoint, non-finite values, times
                not starting at 0 or decreasing, a jump (different positions at one time),
                duplicate joint names.
        """
        names = tuple(str(n) for n in traj.joint_names)
        pos = np.array(traj.positions, dtype=np.float64)
        times = np.array(traj.times, dtype=np.float64).reshape(-1)
        if pos.ndim == 1 and len(names) == 1:
            pos = pos[:, None]
        if len(set(names)) != len(names) or not names:
            raise ValueError(f"trajectory joint names must be distinct and non-empty: {names}")
        if pos.ndim != 2 or pos.shape != (times.size, len(names)) or times.size == 0:
            raise ValueError(
                f"trajectory positions must be (N, J) = ({times.size}, {len(names)}) to match "
                f"times and joint_names, got {pos.shape}"
            )
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(times))):
            raise ValueError("trajectory positions and times must be finite (no NaN or inf)")
        if abs(times[0]) > 1e-9 or np.any(np.diff(times) < 0):
            raise ValueError("trajectory times must start at 0 and never decrease")
        same_time = np.diff(times) == 0
        if np.any(np.abs(np.diff(pos, axis=0))[same_time] > 1e-9):
            raise ValueError("trajectory jumps: two waypoints at one time with different positions")
        return cls(names, pos, times)

    @classmethod
    def linear(
        cls,
        joint_names: Sequence[str],
        start: Sequence[float],
        goal: Sequence[float],
        *,
        max_velocity: float = 0.5,
        min_duration: float = 0.2,
        samples: int = 20,
    ) -> JointTrajectory:
        """A straight line in joint space from ``start`` to ``goal`` at constant speed.

        Args:
            joint_names: the J joints.
            start: J start positions.
            goal: J goal positions.
            max_velocity: speed of the fastest joint (rad/s or m/s).
            min_duration: shortest duration (s).
            samples: number of waypoints (≥ 2).
        """
        a, b = np.asarray(start, float), np.asarray(goal, float)
        duration = max(min_duration, float(np.max(np.abs(b - a))) / max_velocity)
        s = np.linspace(0.0, 1.0, max(2, samples))
        return cls.from_any(_Plain(tuple(joint_names), a + s[:, None] * (b - a), s * duration))

    @property
    def duration(self) -> float:
        """Time of the last waypoint (s)."""
        return float(self.times[-1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity (J,) at time ``t`` (s), clamped to [0, duration]."""
        if self.times.size == 1 or t >= self.times[-1]:
            return self.positions[-1].copy(), np.zeros(len(self.joint_names))
        t = max(t, 0.0)
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        dt = self.times[i + 1] - self.times[i]
        s = (t - self.times[i]) / dt
        vel = (self.positions[i + 1] - self.positions[i]) / dt
        return self.positions[i] + s * (self.positions[i + 1] - self.positions[i]), vel


@dataclass(frozen=True)
class _Plain:
    joint_names: tuple[str, ...]
    positions: np.ndarray
    times: np.ndarray


@dataclass(frozen=True)
class ExecutionResult:
    """How an execution ended.

    Attributes:
        status: ``"succeeded"`` (reached the end and settled), ``"interrupted"`` (stopped
            by the stop event or the callback; the arm holds where it was) or
            ``"not_settled"`` (the end was commanded but the joints did not come within the
            tolerance in time, e.g. blocked by a contact).
        progress: fraction of the trajectory's duration executed, 0..1.
        sim_time: simulated seconds spent, settling included.
        wall_time: wall-clock seconds spent.
        final_positions: measured joint positions at the end, by joint name.
        max_tracking_error: largest |commanded - measured| joint error seen (rad or m).
    """

    status: str
    progress: float
    sim_time: float
    wall_time: float
    final_positions: dict[str, float]
    max_tracking_error: float

    @property
    def ok(self) -> bool:
        """True when the trajectory ran to its end and settled."""
        return self.status == "succeeded"


def check_within_limits(traj: JointTrajectory, limits: dict[str, tuple[float, float]]) -> None:
    """Raises ValueError when a waypoint leaves a joint's position limits (1e-6 slack)."""
    for j, name in enumerate(traj.joint_names):
        lo, hi = limits[name]
        col = traj.positions[:, j]
        if np.any(col < lo - 1e-6) or np.any(col > hi + 1e-6):
            bad = col[(col < lo - 1e-6) | (col > hi + 1e-6)][0]
            raise ValueError(
                f"trajectory moves {name} to {bad:.4f}, outside its limits [{lo:.4f}, {hi:.4f}]"
            )
