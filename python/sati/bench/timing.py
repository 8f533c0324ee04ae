"""Time parametrization: SATI's TOTG beside toppra on the same planned paths.

Paths: SATI's RRTConnect plans (the straight motion not tried, so they turn) on the seeded
tabletop problems of the dual-arm robot and on the MotionBenchMaker Panda problems (the first
``--mbm-per-scenario`` of each scenario); only paths with at least one corner are kept. Each
path is timed by SATI (``time_path``, the plan's own parametrization: TOTG, blends checked
against the problem's scene) and by toppra (TOPP-RA, Pham and Pham 2018; PyPI, the ``bench``
extra) under the same limits: the URDF velocity limits and one stated acceleration limit for
every joint. toppra times a cubic spline through the path's waypoints (its usual use, as mplib
does), which leaves the checked path between them; SATI blends the corners within 0.1 rad and
checks the blends. Every trajectory is judged from waypoints 10 ms apart
(sati.bench.timing_judge): velocity and acceleration within 1 % of their limits, and its
deviation from the path's polyline.
"""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from sati.bench.timing_judge import path_deviation, peak_rates

#: Spacing of the judged waypoints, s (SATI is asked for it as sample_dt).
SAMPLE_DT = 0.01
#: A trajectory keeps its limits when no ratio to a limit exceeds this.
TOLERANCE = 1.01
@dataclass(frozen=True)
class Case:
    """One path to time: the group, its (K, J) waypoints, the scene and the start state."""

    suite: str
    group: str
    path: np.ndarray
    objects: tuple[dict[str, Any], ...]
    state: dict[str, float]


@dataclass(frozen=True)
class Timed:
    """One parametrization of one path, judged."""

    duration: float
    compute_s: float
    velocity: float       # largest ratio to a velocity limit
    acceleration: float   # largest ratio to an acceleration limit
    deviation: float      # rad from the path's polyline
    stops: int = 0

    @property
    def within_limits(self) -> bool:
        return self.velocity <= TOLERANCE and self.acceleration <= TOLERANCE


def _judge(times: np.ndarray, positions: np.ndarray, path: np.ndarray, vmax: np.ndarray,
           amax: np.ndarray, compute_s: float, stops: int = 0) -> Timed:
    rates = peak_rates(times, positions, vmax, amax)
    return Timed(float(times[-1]), compute_s, rates.velocity, rates.acceleration,
                 path_deviation(positions, path), stops)


class Toppra:
    """toppra 0.6: TOPP-RA with joint velocity and acceleration constraints on a cubic spline
    through the waypoints (chord-length parameter, toppra's default grid), the
    ParametrizeConstAccel output."""

    def __init__(self) -> None:
        import toppra

        logging.getLogger("toppra").setLevel(logging.WARNING)
        self.ta = toppra

    def time(self, waypoints: np.ndarray, path: np.ndarray, vmax: np.ndarray,
             amax: np.ndarray) -> Timed | None:
        """Times the spline through waypoints; judged against path. None when toppra fails."""
        ta = self.ta
        steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        keep = np.concatenate([[True], steps > 1e-9])
        waypoints, steps = waypoints[keep], steps[steps > 1e-9]
        ss = np.concatenate([[0.0], np.cumsum(steps)])
        t0 = time.perf_counter()
        spline = ta.SplineInterpolator(ss / ss[-1], waypoints)
        constraints = [ta.constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
                       ta.constraint.JointAccelerationConstraint(np.column_stack([-amax, amax]))]
        instance = ta.algorithm.TOPPRA(constraints, spline, parametrizer="ParametrizeConstAccel")
        trajectory = instance.compute_trajectory(0, 0)
        compute = time.perf_counter() - t0
        if trajectory is None:
            return None
        times = np.append(np.arange(0.0, trajectory.duration, SAMPLE_DT), trajectory.duration)
        return _judge(times, np.asarray(trajectory(times)), path, vmax, amax, compute)


def _tabletop_cases(core: Any, n: int, seed: int) -> tuple[dict[str, Any], list[Case]]:
    """load_robot's reply for the dual-arm robot and its tabletop paths with corners."""
    from sati.bench.planning import URDF, make_problems
    from sati.errors import CoreError

    info = core.load_robot(str(URDF))
    cases = []
    for prob in make_problems(n, seed=seed, core=core):
        core.set_scene(clear=True, objects=prob.boxes)
        state = core.set_state(named_state="ready")
        goal = ({"goal_positions": prob.goal_positions} if prob.goal_kind == "joints" else
                {"goal_position": prob.goal_position, "goal_orientation": prob.goal_orientation})
        try:
            res = core.plan(prob.group, direct=False, timeout=5.0, **goal)
        except CoreError:
            continue
        if len(res.path) >= 3:
            cases.append(Case("tabletop", prob.group, res.path, prob.boxes, state))
    return info, cases


def _mbm_cases(core: Any, per_scenario: int) -> tuple[dict[str, Any], list[Case]]:
    """load_robot's reply for the robowflex Panda and its MBM paths with corners."""
    from sati.bench import mbm
    from sati.errors import CoreError

    root = mbm.resources()
    info = core.load_robot(str(root / "panda.urdf"), srdf=str(root / "panda.srdf"))
    cases = []
    for prob in mbm.problems(root, per_scenario=per_scenario):
        core.set_scene(clear=True, objects=list(prob.objects))
        try:
            res = core.plan(prob.group, goal_joints=prob.goal, state=prob.start, timeout=5.0)
        except CoreError:
            continue
        if len(res.path) >= 3:
            cases.append(Case("mbm", prob.group, res.path, prob.objects, prob.start))
    return info, cases


def _time_cases(core: Any, info: dict[str, Any], cases: list[Case], toppra: Toppra | None,
                amax_all: float) -> dict[str, list]:
    """SATI and toppra on every case of one suite (the suite's robot loaded, info its reply)."""
    joints = {j["name"]: j for j in info["joints"]}
    out: dict[str, list] = {"sati": [], "toppra": []}
    for case in cases:
        core.set_scene(clear=True, objects=list(case.objects))
        res = core.time_path(case.group, case.path, state=case.state, max_acceleration=amax_all,
                             sample_dt=SAMPLE_DT)
        names = res.trajectory.joint_names
        vmax = np.array([joints[n]["max_velocity"] for n in names])
        amax = np.full(len(names), amax_all)
        traj = res.trajectory
        out["sati"].append(_judge(traj.times, traj.positions, case.path, vmax, amax,
                                  res.time_seconds, res.corner_stops))
        if toppra is not None:
            out["toppra"].append(toppra.time(case.path, case.path, vmax, amax))
    return out


def _summary(timed: list[Timed | None], reference: list[Timed]) -> dict[str, Any]:
    ok = [t for t in timed if t is not None]
    pairs = [(t.duration, r.duration) for t, r in zip(timed, reference, strict=True) if t is not None]
    return {
        "paths": len(timed),
        "failed": len(timed) - len(ok),
        "duration_median_s": float(np.median([t.duration for t in ok])) if ok else None,
        "duration_ratio_to_sati_median": float(np.median([a / b for a, b in pairs])) if pairs else None,
        "within_limits_rate": float(np.mean([t.within_limits for t in ok])) if ok else None,
        "velocity_ratio_max": max((t.velocity for t in ok), default=None),
        "acceleration_ratio_max": max((t.acceleration for t in ok), default=None),
        "deviation_median_rad": float(np.median([t.deviation for t in ok])) if ok else None,
        "deviation_max_rad": max((t.deviation for t in ok), default=None),
        "compute_median_ms": float(np.median([t.compute_s for t in ok]) * 1e3) if ok else None,
        "stops": sum(t.stops for t in ok),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--suite", default="tabletop,mbm", help="comma-separated path sets: tabletop, mbm")
    parser.add_argument("--problems", type=int, default=40, help="tabletop problems planned (default 40)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the tabletop problems (default 0)")
    parser.add_argument("--mbm-per-scenario", type=int, default=10,
                        help="MBM problems per scenario (default 10: 70 of the 700)")
    parser.add_argument("--max-acceleration", type=float, default=3.0,
                        help="acceleration limit of every joint, rad/s^2 (default 3, SATI's default)")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Plans the suites' paths, times each with SATI and toppra, judges every trajectory.

    Returns:
        {"max_acceleration", "sample_dt", "tolerance", "toppra", "suites": {suite: {"paths",
        "timers": {name: summary}}}}; toppra is a version string or the reason it was skipped.
    """
    from sati.core import CoreProcess

    suites = [s for s in str(args.suite).split(",") if s]
    unknown = set(suites) - {"tabletop", "mbm"}
    if unknown:
        raise SystemExit(f"sati bench timing: unknown suite {sorted(unknown)} (tabletop, mbm)")
    try:
        toppra: Toppra | None = Toppra()
        from importlib.metadata import version

        toppra_state = f"toppra {version('toppra')}"
    except ImportError:
        toppra, toppra_state = None, "skipped: toppra is not installed (pip install toppra, the bench extra)"
    result: dict[str, Any] = {"max_acceleration": args.max_acceleration, "sample_dt": SAMPLE_DT,
                              "tolerance": TOLERANCE, "toppra": toppra_state, "suites": {}}
    with CoreProcess() as core:
        for suite in suites:
            info, cases = (_tabletop_cases(core, args.problems, args.seed) if suite == "tabletop"
                           else _mbm_cases(core, args.mbm_per_scenario))
            timed = _time_cases(core, info, cases, toppra, args.max_acceleration)
            timers = {name: _summary(values, timed["sati"]) for name, values in timed.items() if values}
            result["suites"][suite] = {"paths": len(cases),
                                       "corners_median": float(np.median([len(c.path) - 2 for c in cases]))
                                       if cases else None, "timers": timers}
    return result


def format(result: dict[str, Any]) -> str:
    """One table per suite: duration, limits, deviation and compute time of each timer."""
    lines = [(f"acceleration limit {result['max_acceleration']} rad/s^2 (every joint), URDF velocity limits; "
             f"judged from waypoints {result['sample_dt'] * 1e3:.0f} ms apart, tolerance "
             f"{(result['tolerance'] - 1) * 100:.0f} %; {result['toppra']}")]
    for suite, s in result["suites"].items():
        lines += ["", f"{suite}: {s['paths']} paths with corners (median {s['corners_median']} corners)",
                  (f"{'timer':<16}{'duration s':>11}{'vs sati':>9}{'in limits':>10}{'vel':>7}{'acc':>7}"
                  f"{'dev rad':>9}{'dev max':>9}{'ms':>8}{'stops':>7}{'failed':>7}")]
        for name, t in s["timers"].items():
            if t["duration_median_s"] is None:
                lines.append(f"{name:<16}{'all failed':>11}")
                continue
            lines.append(f"{name:<16}{t['duration_median_s']:>11.3f}{t['duration_ratio_to_sati_median']:>9.3f}"
                         f"{t['within_limits_rate']:>10.0%}{t['velocity_ratio_max']:>7.3f}"
                         f"{t['acceleration_ratio_max']:>7.3f}{t['deviation_median_rad']:>9.4f}"
                         f"{t['deviation_max_rad']:>9.4f}{t['compute_median_ms']:>8.2f}{t['stops']:>7}"
                         f"{t['failed']:>7}")
    lines += ["", ("vs sati: median over paths of duration / SATI's duration; vel, acc: largest ratio to a "
                  "limit; dev: distance from the path's polyline; ms: compute time (SATI in the core, blend "
                  "collision checks included; toppra in Python)")]
    return "\n".join(lines)
