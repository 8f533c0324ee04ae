"""The Trajectory value of sati.core (no core needed)."""

from __future__ import annotations

import numpy as np
import pytest

from sati.core import Trajectory


def make() -> Trajectory:
    return Trajectory(("a", "b"), np.array([[0.0, 0.0], [1.0, 2.0], [1.0, 0.0]]), np.array([0.0, 1.0, 3.0]))


def test_interpolates_linearly_and_clamps() -> None:
    dut = make()
    assert dut.duration == 3.0 and len(dut) == 3
    np.testing.assert_allclose(dut.at(0.5), [0.5, 1.0])
    np.testing.assert_allclose(dut.at(2.0), [1.0, 1.0])
    np.testing.assert_allclose(dut.at(-1.0), [0.0, 0.0])
    np.testing.assert_allclose(dut.at(10.0), [1.0, 0.0])
    assert dut.at([0.0, 0.5, 3.0]).shape == (3, 2)


def test_resample_and_densify_keep_the_ends() -> None:
    dut = make()
    times, q = dut.resample(0.25)
    assert times[0] == 0.0 and times[-1] == 3.0 and q.shape == (len(times), 2)
    dense = dut.densify(0.1)
    np.testing.assert_allclose(dense[0], [0, 0])
    np.testing.assert_allclose(dense[-1], [1, 0])
    assert np.max(np.linalg.norm(np.diff(dense, axis=0), axis=1)) <= 0.1 + 1e-12
    # Every vertex survives densification, so no corner is cut.
    assert any(np.allclose(row, [1.0, 2.0]) for row in dense)


def test_is_read_only() -> None:
    dut = make()
    with pytest.raises(ValueError):
        dut.positions[0, 0] = 5.0
    with pytest.raises(AttributeError):
        dut.times = np.zeros(3)  # type: ignore[misc]


@pytest.mark.parametrize(
    ("names", "positions", "times", "message"),
    [
        (("a",), [[0.0, 1.0]], [0.0], "shape"),
        (("a",), [[0.0], [1.0]], [1.0, 0.0], "decrease"),
        (("a",), np.zeros((0, 1)), [], "at least one"),
    ],
)
def test_refuses_inconsistent_data(names: tuple, positions: list, times: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Trajectory(names, np.asarray(positions, dtype=float), np.asarray(times, dtype=float))


def test_from_wire_reads_a_plan_reply() -> None:
    dut = Trajectory.from_wire({"joint_names": ["j1", "j2"], "positions": [[0, 1], [2, 3]], "times": [0, 0.5]})
    assert dut.joint_names == ("j1", "j2")
    np.testing.assert_allclose(dut.at(0.25), [1.0, 2.0])
    with pytest.raises(ValueError, match="dt"):
        dut.resample(0.0)
