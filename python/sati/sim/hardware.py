"""The simulation behind the engine's hardware interfaces (:mod:`sati.engine.interfaces`):
thin adapters over :class:`~sati.sim.simulation.Simulation`'s public methods."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from sati.sim.camera import OrganizedCloud
from sati.sim.gripper import GripperResult
from sati.sim.simulation import Simulation
from sati.sim.trajectory import ExecutionResult


class SimRobot:
    """The simulated dual-arm Panda as an engine ``Robot``."""

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim

    def joint_state(self) -> dict[str, float]:
        return self._sim.joint_state()

    def ready_positions(self, side: str) -> dict[str, float]:
        return self._sim.ready_positions(side)

    def execute(self, trajectory: Any, *, stop_event: threading.Event | None = None,
                should_continue: Callable[[], bool] | None = None,
                on_progress: Callable[[float], None] | None = None) -> ExecutionResult:
        return self._sim.execute(trajectory, stop_event=stop_event, should_continue=should_continue,
                                 on_progress=on_progress)

    def interrupt(self) -> None:
        self._sim.interrupt()

    def open_gripper(self, side: str, *, stop_event: threading.Event | None = None) -> GripperResult:
        return self._sim.open_gripper(side, stop_event=stop_event)

    def close_gripper(self, side: str, *, stop_event: threading.Event | None = None) -> GripperResult:
        return self._sim.close_gripper(side, stop_event=stop_event)

    def gripper_width(self, side: str) -> float:
        return self._sim.gripper_width(side)

    def open_width(self) -> float:
        return self._sim.params.gripper.open_width

    def hand_pose(self, side: str) -> tuple[Any, Any]:
        return self._sim.link_pose(f"{side}_hand")


class SimCamera:
    """The simulated head camera as an engine ``Camera``."""

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim

    def capture(self) -> OrganizedCloud:
        return self._sim.capture()
