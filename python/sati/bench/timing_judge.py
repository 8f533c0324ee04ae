"""An independent judge of timed joint trajectories: limits, deviation from the path, stops.

It looks only at the timed waypoints (as the simulation executes them: linear interpolation)
and the geometric path, never at how they were computed, so it judges SATI's and toppra's
trajectories alike.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rates:
    """Largest joint velocity and acceleration of a trajectory, each as a ratio to its limit
    (1.0 = at the limit), and where the acceleration peaks (s from the start)."""

    velocity: float
    acceleration: float
    acceleration_time: float


def peak_rates(times: np.ndarray, positions: np.ndarray, max_velocity: np.ndarray,
               max_acceleration: np.ndarray) -> Rates:
    """Velocity of each waypoint-to-waypoint piece and acceleration between neighbouring pieces
    (their velocity change over the time between their midpoints), the trajectory starting and
    ending at rest: the average velocity and acceleration of the motion over those spans, which
    stay within any bound the motion keeps.

    Args:
        times: (N,) s, increasing. positions: (N, J). max_velocity, max_acceleration: (J,).
    """
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)
    dt = np.diff(t)
    keep = dt > 0
    v = np.diff(q, axis=0)[keep] / dt[keep, None]
    mid = 0.5 * (t[1:] + t[:-1])[keep]
    # At rest before the first piece (at t[0]) and after the last one (at t[-1]).
    v_all = np.vstack([np.zeros((1, q.shape[1])), v, np.zeros((1, q.shape[1]))])
    mid_all = np.concatenate([[t[0]], mid, [t[-1]]])
    a = np.diff(v_all, axis=0) / np.diff(mid_all)[:, None]
    acc = np.max(np.abs(a) / max_acceleration, axis=1)
    k = int(np.argmax(acc))
    return Rates(float(np.max(np.abs(v) / max_velocity)) if len(v) else 0.0, float(acc[k]),
                 float(0.5 * (mid_all[k] + mid_all[k + 1])))


def path_deviation(positions: np.ndarray, path: np.ndarray) -> float:
    """Largest joint-space distance of the trajectory's waypoints and of the middle of each of
    its pieces from the polyline path, rad."""
    q = np.asarray(positions, dtype=float)
    pts = np.vstack([q, 0.5 * (q[1:] + q[:-1])])
    p = np.asarray(path, dtype=float)
    if len(p) == 1:
        return float(np.max(np.linalg.norm(pts - p[0], axis=1)))
    a, b = p[:-1], p[1:]
    ab = b - a
    f = np.einsum("nkj,kj->nk", pts[:, None, :] - a[None], ab) / np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    foot = a[None] + np.clip(f, 0.0, 1.0)[..., None] * ab[None]
    return float(np.max(np.min(np.linalg.norm(pts[:, None, :] - foot, axis=2), axis=1)))


def rest_to_rest_duration(path: np.ndarray, max_velocity: np.ndarray,
                          max_acceleration: np.ndarray) -> float:
    """Duration of stopping at every vertex: a trapezoidal speed profile along each segment
    whose speed and acceleration bounds are the largest that keep every joint within its
    limits (SATI's profile before TOTG), s."""
    total = 0.0
    for a, b in itertools.pairwise(np.asarray(path, dtype=float)):
        length = float(np.linalg.norm(b - a))
        if length < 1e-12:
            continue
        u = np.abs((b - a) / length)
        moving = u > 1e-12
        v = float(np.min(max_velocity[moving] / u[moving]))
        acc = float(np.min(max_acceleration[moving] / u[moving]))
        total += length / v + v / acc if length * acc >= v * v else 2.0 * np.sqrt(length / acc)
    return total


def corner_speeds(times: np.ndarray, positions: np.ndarray, path: np.ndarray,
                  window: float) -> np.ndarray:
    """For each interior vertex of path, the smallest joint-space speed of the trajectory's
    pieces whose middle lies within window (rad) of it: about 0 where the motion stops there."""
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)
    dt = np.diff(t)
    keep = dt > 0
    speed = np.linalg.norm(np.diff(q, axis=0), axis=1)[keep] / dt[keep]
    mid = (0.5 * (q[1:] + q[:-1]))[keep]
    out = []
    for vertex in np.asarray(path, dtype=float)[1:-1]:
        near = np.linalg.norm(mid - vertex, axis=1) <= window
        out.append(float(np.min(speed[near])) if np.any(near) else float("nan"))
    return np.asarray(out)
