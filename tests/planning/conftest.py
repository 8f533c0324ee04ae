"""Fixtures of the planning tests: the loaded dual-arm robot and the pybullet judge."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sati.bench.collision_judge import PybulletJudge
from sati.bench.planning import SRDF, URDF
from sati.core import CoreProcess


@pytest.fixture(scope="module")
def robot(core: CoreProcess) -> dict:
    """The dual-arm robot loaded into the module's core (load_robot's reply)."""
    return core.load_robot(str(URDF))


@pytest.fixture(scope="module")
def judge() -> Iterator[PybulletJudge]:
    """A pybullet judge on the dual-arm URDF, shared by a module's tests."""
    j = PybulletJudge(URDF, SRDF)
    yield j
    j.close()
