"""Motion planning on the MotionBenchMaker Panda set: SATI beside mplib and pybullet-planning.

Problems: the 7 MBM scenarios (sati.bench.mbm), each a MoveIt scene of boxes and cylinders
with a start state and a joint goal for the robowflex Panda. Every planner gets the same
problems, one core, the same time limit; every returned path is judged by pybullet
(getClosestPoints on the same URDF, the true shapes, states judge_step rad apart). VAMP's
published figures are quoted, not run.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from sati.bench import mbm
from sati.bench.planner_outcome import Outcome, text_of
from sati.bench.stats import summarize

#: VAMP (Thomason et al., ICRA 2024), Panda on the MBM set, as the issue quotes it for this
#: machine class: every problem solved, median 84 us.
VAMP_QUOTED = {"success_rate": 1.0, "median_ms": 0.084}
ARM = [f"panda_joint{i}" for i in range(1, 8)]


class SatiMbm:
    """The core with the robowflex Panda loaded."""

    name = "sati"

    def __init__(self, core: Any, root: Path, timeout: float, seed: int) -> None:
        self.core, self.timeout, self.seed = core, timeout, seed
        self.info = core.load_robot(str(root / "panda.urdf"), srdf=str(root / "panda.srdf"))

    def solve(self, prob: mbm.MbmProblem) -> Outcome:
        from sati.errors import CoreError

        self.core.set_scene(clear=True, objects=list(prob.objects))
        t0 = time.perf_counter()
        try:
            res = self.core.plan(prob.group, goal_joints=prob.goal, state=prob.start, timeout=self.timeout,
                                 seed=self.seed)
        except CoreError as e:
            return Outcome(False, time.perf_counter() - t0, error=e.code)
        ok = res.planning_time <= self.timeout
        return Outcome(ok, res.planning_time, res.path, "" if ok else "over time")


def _clean_for_mplib(root: Path, workdir: Path) -> Path:
    """A copy of the robowflex Panda whose OBJ meshes lack the line elements (``l`` and
    two-vertex ``f``) that mplib's loader refuses; the geometry is unchanged."""
    import shutil

    for obj in (root / "meshes").rglob("*.obj"):
        out = workdir / obj.relative_to(root)
        out.parent.mkdir(parents=True, exist_ok=True)
        keep = [ln for ln in obj.read_text().splitlines()
                if not ln.startswith("l ") and not (ln.startswith("f ") and len(ln.split()) < 4)]
        out.write_text("\n".join(keep) + "\n")
    for name in ("panda.urdf", "panda.srdf"):
        shutil.copy(root / name, workdir / name)
    return workdir / "panda.urdf"


class MplibMbm:
    """mplib (OMPL RRTConnect + FCL from Python) on the same URDF and shapes."""

    name = "mplib"

    def __init__(self, root: Path, workdir: Path, timeout: float) -> None:
        import mplib
        from mplib.collision_detection import fcl

        self.mplib, self.fcl, self.timeout = mplib, fcl, timeout
        urdf = _clean_for_mplib(root, workdir)
        self.planner = mplib.Planner(urdf=str(urdf), srdf=str(urdf.with_suffix(".srdf")),
                                     move_group="panda_link8")
        self.names = list(self.planner.user_joint_names)

    def _shape(self, obj: dict[str, Any]) -> Any:
        kind = obj.get("shape", "box")
        if kind == "box":
            return self.fcl.Box(list(obj["size"]))
        if kind == "cylinder":
            return self.fcl.Cylinder(obj["radius"], obj["length"])
        return self.fcl.Sphere(obj["radius"])

    def solve(self, prob: mbm.MbmProblem) -> Outcome:
        world = self.planner.planning_world
        for name in list(world.get_object_names()):
            world.remove_object(name)
        for obj in prob.objects:
            x, y, z, w = obj["orientation"]
            pose = self.mplib.Pose(p=list(obj["position"]), q=[w, x, y, z])
            world.add_object(obj["id"], self.fcl.CollisionObject(self._shape(obj), pose))
        start = np.array([prob.start.get(n, 0.0) for n in self.names])
        goal = start.copy()
        for i, n in enumerate(self.names):
            goal[i] = prob.goal.get(n, goal[i])
        t0 = time.perf_counter()
        res = self.planner.plan_qpos([goal], start, planning_time=self.timeout)
        seconds = time.perf_counter() - t0
        if res["status"] != "Success":
            return Outcome(False, seconds, error=str(res["status"])[:40])
        ok = seconds <= self.timeout
        return Outcome(ok, seconds, np.asarray(res["position"])[:, :7], "" if ok else "over time")


class PybulletPlanningMbm:
    """pybullet-planning's RRT-Connect with pybullet collision checks (client 0 only)."""

    name = "pybullet_planning"

    def __init__(self, root: Path, timeout: float) -> None:
        import xml.etree.ElementTree as ET

        import pybullet_planning as pp

        self.pp, self.timeout = pp, timeout
        if pp.connect(use_gui=False) != 0:
            raise RuntimeError("pybullet-planning needs the first pybullet client of the process")
        self.robot = pp.load_pybullet(str(root / "panda.urdf"), fixed_base=True)
        names = {text_of(pp.get_joint_name(self.robot, j)): j for j in pp.get_joints(self.robot)}
        self.joints = [names[n] for n in ARM]
        links = {text_of(pp.get_link_name(self.robot, link)): link for link in pp.get_links(self.robot)}
        links[text_of(pp.get_link_name(self.robot, pp.BASE_LINK))] = pp.BASE_LINK
        self.disabled = {(links[e.get("link1")], links[e.get("link2")])
                         for e in ET.parse(root / "panda.srdf").getroot().iter("disable_collisions")
                         if e.get("link1") in links and e.get("link2") in links}
        self.bodies: list[int] = []

    def _body(self, obj: dict[str, Any]) -> int:
        pp = self.pp
        kind = obj.get("shape", "box")
        if kind == "box":
            body = pp.create_box(*obj["size"])
        elif kind == "cylinder":
            body = pp.create_cylinder(obj["radius"], obj["length"])
        else:
            body = pp.create_sphere(obj["radius"])
        pp.set_pose(body, (obj["position"], obj["orientation"]))
        return body

    def solve(self, prob: mbm.MbmProblem) -> Outcome:
        pp = self.pp
        for b in self.bodies:
            pp.remove_body(b)
        self.bodies = [self._body(o) for o in prob.objects]
        pp.set_joint_positions(self.robot, self.joints, [prob.start[n] for n in ARM])
        t0 = time.perf_counter()
        path = pp.plan_joint_motion(self.robot, self.joints, [prob.goal[n] for n in ARM], obstacles=self.bodies,
                                    self_collisions=True, disabled_collisions=self.disabled,
                                    max_time=self.timeout)
        seconds = time.perf_counter() - t0
        if path is None:
            return Outcome(False, seconds, error="no path")
        ok = seconds <= self.timeout
        return Outcome(ok, seconds, np.asarray(path), "" if ok else "over time")

    def close(self) -> None:
        self.pp.disconnect()


def _summary(outcomes: list[Outcome], free: list[bool]) -> dict[str, Any]:
    solved = [o for o in outcomes if o.ok]
    return {
        "problems": len(outcomes),
        "success_rate": len(solved) / max(1, len(outcomes)),
        "collision_free_rate": (sum(free) / len(free)) if free else None,
        "planning_time": summarize([o.seconds for o in outcomes]),
        "failures": sorted({o.error for o in outcomes if not o.ok}),
    }


def run_mbm(*, per_scenario: int, timeout: float, peers: list[str], judge_step: float, seed: int = 1) -> dict[str, Any]:
    """Every planner on the first per_scenario problems of each MBM scenario, judged.

    Returns:
        {"per_scenario", "timeout_s", "judge", "planners": {name: {scenario: summary, "all":
        summary}}, "vamp_quoted", "speedup_vs_mplib"} (ratio of medians over all problems).
    """
    from sati.bench.collision_judge import PybulletJudge, densify
    from sati.core import CoreProcess

    root = mbm.resources()
    problems = mbm.problems(root, per_scenario=per_scenario)
    planners: list[Any] = []
    if "pybullet_planning" in peers:
        try:  # it must own pybullet client 0: connect before the judge
            planners.append(PybulletPlanningMbm(root, timeout))
        except RuntimeError:
            pass
    judge = PybulletJudge(root / "panda.urdf", root / "panda.srdf")
    results: dict[str, Any] = {}
    with CoreProcess() as core, tempfile.TemporaryDirectory() as tmp:
        planners.insert(0, SatiMbm(core, root, timeout, seed))
        if "mplib" in peers:
            planners.insert(1, MplibMbm(root, Path(tmp), timeout))
        for planner in planners:
            per: dict[str, tuple[list[Outcome], list[bool]]] = {}
            for prob in problems:
                out = planner.solve(prob)
                outs, free = per.setdefault(prob.scenario, ([], []))
                outs.append(out)
                if out.ok:
                    judge.set_boxes(prob.objects)
                    judge.set_state(list(prob.start), list(prob.start.values()))
                    world, self_ = judge.path_clearance(ARM, densify(out.path, judge_step))
                    free.append(min(world, self_) >= -1e-3)
            summary = {name: _summary(*v) for name, v in per.items()}
            summary["all"] = _summary([o for v in per.values() for o in v[0]], [f for v in per.values() for f in v[1]])
            results[planner.name] = summary
            if hasattr(planner, "close"):
                planner.close()
    judge.close()
    speedup = None
    if "mplib" in results:
        speedup = results["mplib"]["all"]["planning_time"]["median_ms"] / max(
            1e-9, results["sati"]["all"]["planning_time"]["median_ms"])
    return {
        "per_scenario": per_scenario,
        "timeout_s": timeout,
        "judge": f"pybullet getClosestPoints on the robowflex Panda, true shapes, states {judge_step} rad apart; "
                 "collision-free = distance >= -1 mm",
        "planners": results,
        "vamp_quoted": VAMP_QUOTED,
        "speedup_vs_mplib": speedup,
    }


def format_mbm(result: dict[str, Any]) -> str:
    """One row per planner and scenario."""
    head = (f"MotionBenchMaker Panda, {result['per_scenario']} problems per scenario, timeout "
            f"{result['timeout_s']} s")
    lines = [head, result["judge"], "",
             f"{'planner':<19}{'scenario':<18}{'solved':>8}{'free':>7}{'median ms':>11}{'p95 ms':>9}"]
    for name, per in result["planners"].items():
        for scenario, s in per.items():
            free = s["collision_free_rate"]
            lines.append(f"{name:<19}{scenario:<18}{s['success_rate']:>8.1%}"
                         f"{(free if free is not None else float('nan')):>7.0%}"
                         f"{s['planning_time']['median_ms']:>11.2f}{s['planning_time']['p95_ms']:>9.1f}")
    q = result["vamp_quoted"]
    lines.append(f"{'vamp (quoted)':<19}{'all':<18}{q['success_rate']:>8.1%}{'':>7}{q['median_ms']:>11.3f}")
    if result["speedup_vs_mplib"] is not None:
        lines.append(f"sati vs mplib: {result['speedup_vs_mplib']:.1f}x (ratio of medians, same run)")
    return "\n".join(lines)
