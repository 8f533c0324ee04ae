"""The hardware edge of the engine: what it needs of a robot and of a camera.

The engine uses only these protocols, never the simulator, so that a real dual-arm robot and
a real RGB-D camera can be added later by implementing them. The simulation implements them
in :mod:`sati.sim.hardware`. Ground truth (true object poses, for tests, the benchmark's
judge and the renderer) is a separate handle, :class:`GroundTruth`, which the engine never
reads.

Frames: world frame, z up, the robot's base at the origin; lengths in metres, angles in
radians, quaternions (x, y, z, w).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

#: (position (m), orientation (x, y, z, w)), world frame.
PoseTuple = tuple[Sequence[float], Sequence[float]]


@runtime_checkable
class MotionResult(Protocol):
    """How a trajectory execution ended."""

    status: str                #: "succeeded", "interrupted", "not_settled", ...
    max_tracking_error: float  #: largest joint error at the end (rad)

    @property
    def ok(self) -> bool: ...


@runtime_checkable
class GripperOutcome(Protocol):
    """How a gripper motion ended."""

    status: str   #: "holding", "empty", "open" or "interrupted"
    width: float  #: distance between the fingers at the end (m)


@runtime_checkable
class Robot(Protocol):
    """A dual-arm robot with parallel grippers ("left", "right")."""

    def joint_state(self) -> dict[str, float]:
        """Measured joint positions by name (rad or m). Thread-safe."""
        ...

    def ready_positions(self, side: str) -> dict[str, float]:
        """The arm's ``ready`` joint positions (out of the camera's view of the table)."""
        ...

    def execute(self, trajectory: Any, *, stop_event: threading.Event | None = None,
                should_continue: Callable[[], bool] | None = None,
                on_progress: Callable[[float], None] | None = None) -> MotionResult:
        """Runs a joint trajectory (names, positions, times); reports the fraction done;
        stops when ``stop_event`` is set or ``should_continue()`` is False."""
        ...

    def interrupt(self) -> None:
        """Stops whatever motion runs now, from any thread."""
        ...

    def open_gripper(self, side: str, *, stop_event: threading.Event | None = None) -> GripperOutcome:
        """Opens the fingers fully (releasing what they hold)."""
        ...

    def close_gripper(self, side: str, *, stop_event: threading.Event | None = None) -> GripperOutcome:
        """Closes the fingers until they stall; status "holding" when both touch an object."""
        ...

    def gripper_width(self, side: str) -> float:
        """Measured distance between the fingers (m)."""
        ...

    def open_width(self) -> float:
        """The fingers' distance when fully open (m)."""
        ...

    def hand_pose(self, side: str) -> PoseTuple:
        """The measured pose of the tool frame between the fingertips."""
        ...


@runtime_checkable
class OrganizedCloud(Protocol):
    """One RGB-D frame: (H, W, 3) points in the sensor frame and the sensor's world pose."""

    xyz: np.ndarray          #: float32, m, NaN where there is no return
    rgb: np.ndarray          #: uint8
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]

    def to_world(self) -> np.ndarray:
        """(H, W, 3) points in the world frame."""
        ...


@runtime_checkable
class Camera(Protocol):
    """An RGB-D camera looking at the table."""

    def capture(self) -> OrganizedCloud:
        """One organized cloud with its sensor-to-world pose."""
        ...


@runtime_checkable
class GroundTruth(Protocol):
    """The true state of a simulated world: for tests, the benchmark's judge and the renderer
    only. The engine never reads it."""

    def object_names(self) -> list[str]: ...

    def object_pose(self, name: str) -> PoseTuple: ...

    def held_object(self, side: str) -> str | None: ...
