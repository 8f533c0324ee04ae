"""Fixtures of the planning tests: the loaded dual-arm robot and the pybullet judge."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sati.bench.collision_judge import PybulletJudge
from sati.bench.planning import ROBOTS, SRDF, URDF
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


#: The single-arm Panda of python/sati/robots (the shape, narrow-passage and cloud tests).
PANDA_URDF = ROBOTS / "panda.urdf"
PANDA_SRDF = ROBOTS / "panda.srdf"


@pytest.fixture(scope="module")
def panda(core: CoreProcess) -> dict:
    """The single-arm Panda loaded into the module's core."""
    return core.load_robot(str(PANDA_URDF), srdf=str(PANDA_SRDF))


@pytest.fixture(scope="module")
def panda_judge() -> Iterator[PybulletJudge]:
    """A pybullet judge on the single-arm Panda."""
    j = PybulletJudge(PANDA_URDF, PANDA_SRDF)
    yield j
    j.close()
