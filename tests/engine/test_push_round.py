"""A tall round object pushed with the closed fingers (random scene seed 3: the blue cylinder,
6.4 cm wide and 7.1 cm tall). It usually slides upright to the target; it can still tip over
(seen in a CI run, pushed towards 270°), and then the push must not be reported done: the
report is a failure that names the cylinder."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from sati.bench.action_judge import true_pose
from sati.engine import Session
from testsupport import perceived


@pytest.fixture(scope="module")
def scene3() -> Iterator[Session]:
    with Session(scene="random", seed=3, headless=True) as s:
        yield s


@pytest.mark.parametrize("direction_deg", [0.0, 135.0, 270.0])
def test_a_tall_cylinder_pushed_arrives_upright_or_is_reported(scene3: Session, direction_deg: float) -> None:
    scene3.reset_scene()
    cylinder = perceived(scene3, "blue_cylinder")
    a = math.radians(direction_deg)
    x, y = cylinder.position[0] + 0.08 * math.cos(a), cylinder.position[1] + 0.08 * math.sin(a)
    result = scene3.push(cylinder.id, x, y)
    truth = true_pose(scene3.sim, "blue_cylinder")
    tx, ty, tilt = truth.x, truth.y, math.degrees(truth.tilt)
    if tilt >= 10:  # tipped over: a failure, in the operator's words
        assert not result.ok, f"the cylinder tipped {tilt:.0f}° yet the push was reported done"
        assert result.error.code == "outcome_mismatch", result.error
        assert "blue cylinder" in result.error.message, result.error
        return
    assert result.ok, result.error
    assert math.dist((tx, ty), (x, y)) <= scene3.params.verify.push_target
