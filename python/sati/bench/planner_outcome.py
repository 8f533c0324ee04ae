"""What a planner returns on one benchmark problem, for every planner the planning benchmarks
run (sati.bench.planning's tabletop set, sati.bench.planning_mbm's MotionBenchMaker set)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Outcome:
    """One planner on one problem: success, time (s), the path (rows of the arm's joints)."""

    ok: bool
    seconds: float
    path: np.ndarray | None = None
    error: str = ""
    method: str = ""          # sati: "direct" or "rrtconnect"
    wall_seconds: float = 0.0  # sati: the request's round trip, client side


def text_of(name: str | bytes) -> str:
    """A name as text (pybullet returns link and joint names as bytes)."""
    return name.decode() if isinstance(name, bytes) else name
