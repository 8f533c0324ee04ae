"""Where a held tool meets the object it pushes (engine/actions/push.py ``tool_shifts``)."""

from __future__ import annotations

import math

import numpy as np

from sati.engine.actions.push import FINGER_HALF_WIDTH, TOOL_COVER_MARGIN, tool_shifts
from sati.engine.types import PerceivedObject


def _box(name: str, sx: float, sy: float, sz: float, yaw: float = 0.0) -> PerceivedObject:
    q = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    return PerceivedObject(id="obj-1", name=name, position=(0.5, 0.0, 0.78), orientation=q, size=(sx, sy, sz),
                           color=(0.5, 0.2, 0.6))


def test_a_long_tool_meets_the_target_with_the_fingers_beside_it_and_covering_its_face() -> None:
    stick, box = _box("orange stick", 0.25, 0.03, 0.03), _box("purple box", 0.06, 0.035, 0.054)
    for u in (np.array([1.0, 0.0]), np.array([0.0, -1.0]), np.array([math.sqrt(0.5), math.sqrt(0.5)])):
        dut = tool_shifts(stick, box, u)
        assert len(dut) == 3 and dut[2] == 0.0 and dut[0] == -dut[1] > 0, dut
        across = abs(u[0]) * 0.035 / 2 + abs(u[1]) * 0.06 / 2  # the box's half width across the push
        assert dut[0] - FINGER_HALF_WIDTH > across, "a finger would still meet the box"
        assert dut[0] + across <= 0.25 / 2 - TOOL_COVER_MARGIN + 1e-9, "the tool would not cover the box's face"


def test_a_tool_too_short_to_reach_past_the_fingers_meets_the_target_at_its_centre() -> None:
    short, box = _box("red stick", 0.10, 0.03, 0.03), _box("blue box", 0.06, 0.06, 0.05, yaw=0.3)
    assert tool_shifts(short, box, np.array([1.0, 0.0])) == (0.0,)
