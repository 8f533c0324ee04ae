"""The timing judge of the benchmarks (no core needed): it must flag what breaks a limit."""

from __future__ import annotations

import numpy as np
import pytest

from sati.bench.timing_judge import corner_speeds, path_deviation, peak_rates, rest_to_rest_duration


def trapezoid(length: float, v: float, a: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and 1-joint positions of a rest-to-rest trapezoid, sampled every dt."""
    t_acc = v / a
    total = length / v + v / a
    t = np.append(np.arange(0.0, total, dt), total)
    s = np.where(t < t_acc, 0.5 * a * t ** 2,
                 np.where(t < total - t_acc, 0.5 * a * t_acc ** 2 + v * (t - t_acc),
                          length - 0.5 * a * (total - t) ** 2))
    return t, s[:, None]


def test_a_trapezoid_is_at_its_limits() -> None:
    t, q = trapezoid(2.0, 1.0, 2.0, 0.01)
    dut = peak_rates(t, q, np.array([1.0]), np.array([2.0]))
    assert dut.velocity == pytest.approx(1.0, abs=1e-3)
    assert dut.acceleration == pytest.approx(1.0, abs=0.01)
    assert rest_to_rest_duration(np.array([[0.0], [2.0]]), np.array([1.0]), np.array([2.0])) == pytest.approx(t[-1])


def test_too_fast_is_flagged() -> None:
    t, q = trapezoid(2.0, 1.0, 2.0, 0.01)
    dut = peak_rates(t / 1.1, q, np.array([1.0]), np.array([2.0]))
    assert dut.velocity == pytest.approx(1.1, abs=1e-3)
    assert dut.acceleration == pytest.approx(1.21, abs=0.02)


def test_deviation_and_corner_speed() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    through_corner = np.array([[0.0, 0.0], [0.9, 0.0], [1.0, 0.1], [1.0, 1.0]])
    assert path_deviation(through_corner, path) == pytest.approx(0.05, abs=1e-9)  # the chord middle
    speeds = corner_speeds(np.array([0.0, 1.0, 1.1, 2.0]), through_corner, path, 0.2)
    assert speeds == pytest.approx([np.hypot(0.1, 0.1) / 0.1])
