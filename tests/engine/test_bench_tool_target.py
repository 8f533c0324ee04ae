"""The actions benchmark's choice of a use-as-a-tool request: the held stick's sweep must be
clear for one of the places along the stick the engine tries, up to where the undo starts."""

from __future__ import annotations

import numpy as np

from sati.bench.actions_tool import sweep_is_clear, tool_target
from sati.engine.types import PerceivedObject

STICK = PerceivedObject("obj-9", "orange stick", (0.0, 0.0, 0.0), (0, 0, 0, 1), (0.25, 0.03, 0.03), (1, 0.5, 0))
PUSH_X = np.array([1.0, 0.0])


def box(i: int, x: float, y: float, side: float = 0.04) -> PerceivedObject:
    return PerceivedObject(f"obj-{i}", f"box {i}", (x, y, 0.77), (0, 0, 0, 1), (side, side, side), (0.5, 0.5, 0.5))


class Table:
    def contains(self, x: float, y: float, margin: float) -> bool:
        return abs(x) <= 0.5 - margin and abs(y) <= 0.5 - margin


def test_a_neighbour_on_one_side_leaves_the_shifted_stick_a_clear_sweep() -> None:
    target = box(1, 0.0, 0.0)
    assert sweep_is_clear(STICK, target, [], PUSH_X, 0.10)
    one_side = [box(2, 0.05, 0.13)]  # in the centred stick's sweep, not in the one shifted away from it
    assert sweep_is_clear(STICK, target, one_side, PUSH_X, 0.10)
    both_sides = one_side + [box(3, 0.05, -0.13)]
    assert not sweep_is_clear(STICK, target, both_sides, PUSH_X, 0.10)


def test_an_object_where_the_undo_starts_blocks_the_sweep() -> None:
    target = box(1, 0.0, 0.0)
    beyond = [box(2, 0.19, 0.0)]  # 9 cm past the push target: where the push back starts
    assert not sweep_is_clear(STICK, target, beyond, PUSH_X, 0.10)


def test_the_target_is_one_the_engine_accepts_and_on_the_table() -> None:
    rng = np.random.default_rng(0)
    target, other = box(1, 0.0, 0.0), box(2, 0.3, 0.3)
    chosen = tool_target(STICK, [target], [target, other], Table(), rng, 0.10, lambda o, x, y: x > 0.05)
    assert chosen is not None and chosen[0] is target and chosen[1][0] > 0.05
    assert abs(np.hypot(*chosen[1]) - 0.10) < 1e-9
    assert tool_target(STICK, [target], [target], Table(), rng, 0.10, lambda o, x, y: False) is None
