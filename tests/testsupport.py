"""Helpers for the pytest suites (importable as ``testsupport``: tests/ is on pytest's path)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parent.parent
#: PCL's recorded test data, beside the clone in CI; absent in a user's own clone.
SHARED_DATA = REPO.parent / "shared" / "data"


def core_processes() -> dict[int, int]:
    """pid -> parent pid of every running sati-core process on this machine."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            comm = (entry / "comm").read_text().strip()
            if comm != "sati-core":
                continue
            stat = (entry / "stat").read_text()
            if stat.rsplit(")", 1)[1].split()[0] == "Z":
                continue  # a zombie already exited; its owner has not reaped it yet
            found[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    return found


def shared_data_file(name: str) -> Path:
    """A file of ../shared/data, or a skip with the reason when it is absent."""
    path = SHARED_DATA / name
    if not path.is_file():
        pytest.skip(f"{path} is not present (PCL's test data sits beside the clone in CI only)")
    return path


def wait_until(condition: Callable[[], bool], timeout: float, interval: float = 0.02) -> bool:
    """Polls condition until it is true or timeout seconds passed; returns its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(interval)
    return condition()


def perceived(session: Any, sim_name: str) -> Any:
    """The perceived object nearest to a simulated object's true position (ground truth is
    used here only to pick the object a test means; the engine never sees it)."""
    (x, y, _), _ = session.sim.object_pose(sim_name)
    best = min(session.objects(), key=lambda o: math.dist(o.position[:2], (x, y)))
    assert math.dist(best.position[:2], (x, y)) < 0.03, f"{sim_name} is not among the perceived objects"
    return best


def true_xy_yaw(session: Any, sim_name: str) -> tuple[float, float, float]:
    (x, y, _), (qx, qy, qz, qw) = session.sim.object_pose(sim_name)
    return x, y, math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))


def yaw_error(a: float, b: float, symmetry: float) -> float:
    """|a - b| modulo the object's rotational symmetry (rad)."""
    d = (a - b) % symmetry
    return min(d, symmetry - d)
