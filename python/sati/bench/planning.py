"""Motion planning: SATI's core beside mplib and pybullet-planning on seeded tabletop problems.

Every planner gets the same problems: the dual-arm robot (python/sati/robots/dual_panda.urdf)
at its ``ready`` state, a table and 5-15 boxes on it, and a goal for one arm (a top-down pose
for the hand, or a joint configuration). Each returned path is checked, densely interpolated,
by one independent judge (pybullet getClosestPoints on the same URDF and the unpadded boxes).
VAMP does not build here (its CMake fetches dependencies), so its published figure is quoted.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sati.bench.planner_outcome import Outcome, text_of
from sati.bench.stats import summarize

ROBOTS = Path(__file__).resolve().parent.parent / "robots"
URDF = ROBOTS / "dual_panda.urdf"
SRDF = ROBOTS / "dual_panda.srdf"
#: The table the robot was designed for (python/sati/robots/README.md): top at z = 0.75.
TABLE = {"id": "table", "size": (0.55, 1.0, 0.05), "position": (0.625, 0.0, 0.725)}
TABLE_TOP = 0.75
#: The hand pointing straight down (tool z = -world z), quaternion (x, y, z, w).
DOWN = (1.0, 0.0, 0.0, 0.0)
ARMS = {"left_arm": ("left_hand", 1.0), "right_arm": ("right_hand", -1.0)}
#: VAMP's published median planning time (Thomason et al., "Motions in Microseconds via
#: Vectorized Sampling-Based Planning", ICRA 2024), Panda, MotionBenchMaker problems.
VAMP_PUBLISHED_MEDIAN_MS = 0.035


@dataclass(frozen=True)
class Problem:
    """One planning problem. Poses are in the world (base_link) frame.

    Attributes:
        index: position in the seeded set.
        group: ``left_arm`` or ``right_arm``.
        boxes: the table and the boxes, ``{"id", "size", "position", "orientation"}``.
        goal_kind: ``"pose"`` or ``"joints"``.
        goal_position, goal_orientation: the hand's goal pose (both kinds; for joint goals the
            pose the joint goal was solved for).
        goal_positions: the joint goal (joint goals only).
    """

    index: int
    group: str
    boxes: tuple[dict[str, Any], ...]
    goal_kind: str
    goal_position: tuple[float, float, float]
    goal_orientation: tuple[float, float, float, float] = DOWN
    goal_positions: tuple[float, ...] | None = field(default=None)

    @property
    def link(self) -> str:
        return ARMS[self.group][0]


def _random_scene(rng: np.random.Generator, n_boxes: int) -> list[dict[str, Any]]:
    boxes = [dict(TABLE, orientation=(0.0, 0.0, 0.0, 1.0))]
    for k in range(n_boxes):
        sx, sy = rng.uniform(0.03, 0.08, size=2)
        sz = rng.uniform(0.04, 0.20)
        x, y = rng.uniform(0.40, 0.85), rng.uniform(-0.45, 0.45)
        yaw = rng.uniform(-np.pi, np.pi)
        q = (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))
        boxes.append({"id": f"box{k}", "size": (float(sx), float(sy), float(sz)),
                      "position": (float(x), float(y), TABLE_TOP + float(sz) / 2), "orientation": q})
    return boxes


def _clear_of_boxes(p: np.ndarray, boxes: list[dict[str, Any]], clearance: float) -> bool:
    """True when a top-down hand at p (fingertip point) stays clearance away from every box:
    the hand (~0.23 m tall, ~0.12 m wide) occupies a vertical column above p."""
    for b in boxes[1:]:
        c, s = np.asarray(b["position"]), np.asarray(b["size"])
        horizontal = np.linalg.norm(p[:2] - c[:2]) - 0.5 * np.hypot(s[0], s[1])
        if horizontal < 0.07 + clearance and p[2] - 0.03 < c[2] + s[2] / 2 + clearance:
            return False
    return True


def make_problems(n: int = 100, *, seed: int = 0, joint_goal_share: float = 0.3,
                  core: Any = None) -> list[Problem]:
    """A seeded set of tabletop problems: table plus 5-15 boxes, goals for both arms.

    Goal hand poses are top-down, 10-30 cm above the table, inside the arm's side of the table
    and clear of the boxes. With a core (robot loaded), joint_goal_share of the problems are
    turned into joint goals by solving IK for the pose in that problem's scene.
    """
    rng = np.random.default_rng(seed)
    problems: list[Problem] = []
    while len(problems) < n:
        boxes = _random_scene(rng, int(rng.integers(5, 16)))
        group = "left_arm" if len(problems) % 2 == 0 else "right_arm"
        side = ARMS[group][1]
        for _ in range(100):
            p = np.array([rng.uniform(0.40, 0.75), side * rng.uniform(-0.15, 0.40),
                          TABLE_TOP + rng.uniform(0.10, 0.30)])
            if _clear_of_boxes(p, boxes, 0.02):
                break
        else:
            continue
        yaw = rng.uniform(-np.pi / 2, np.pi / 2)
        q = _quat_mul(DOWN, (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2))))
        problem = Problem(len(problems), group, tuple(boxes), "pose", tuple(float(v) for v in p), q)
        if core is not None and rng.uniform() < joint_goal_share:
            core.set_scene(clear=True, objects=boxes)
            try:
                sol = core.ik(group, p, q, timeout=0.2)
            except Exception:  # noqa: BLE001 - an infeasible joint goal stays a pose goal
                sol = None
            if sol is not None:
                problem = Problem(problem.index, group, tuple(boxes), "joints", problem.goal_position, q,
                                  tuple(float(v) for v in sol["positions"]))
        problems.append(problem)
    return problems


def _quat_mul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


# -- the planners ----------------------------------------------------------------------------


class SatiPlanner:
    """The core (a CoreProcess) with the dual-arm robot loaded."""

    def __init__(self, core: Any, timeout: float, *, direct: bool = True, shape: str = "convex") -> None:
        self.core = core
        self.timeout = timeout
        self.direct = direct
        self.name = "sati" + ("" if direct else "_rrtconnect_only") + ("" if shape == "convex" else "_bvh")
        self.info = core.load_robot(str(URDF), collision_shape=shape)
        self.joint_names = {g["name"]: g["joint_names"] for g in self.info["groups"]}

    def solve(self, prob: Problem) -> Outcome:
        from sati.errors import CoreError

        self.core.set_scene(clear=True, objects=prob.boxes)
        self.core.set_state(named_state="ready")
        start = time.perf_counter()
        try:
            if prob.goal_kind == "joints":
                res = self.core.plan(prob.group, goal_positions=prob.goal_positions, timeout=self.timeout,
                                     direct=self.direct)
            else:
                res = self.core.plan(prob.group, goal_position=prob.goal_position,
                                     goal_orientation=prob.goal_orientation, timeout=self.timeout,
                                     direct=self.direct)
        except CoreError as e:
            return Outcome(False, time.perf_counter() - start, error=e.code)
        wall = time.perf_counter() - start
        ok = res.planning_time <= self.timeout
        return Outcome(ok, res.planning_time, res.path, error="" if ok else "over time",
                       method=res.method, wall_seconds=wall)


def _clean_urdf_for_mplib(workdir: Path) -> Path:
    """A copy of the robot whose OBJ meshes lack the `l` line elements mplib 0.2.1 refuses."""
    meshes = workdir / "meshes" / "franka_panda" / "collision"
    meshes.mkdir(parents=True, exist_ok=True)
    for obj in (ROBOTS / "meshes" / "franka_panda" / "collision").glob("*.obj"):
        lines = [ln for ln in obj.read_text().splitlines() if not ln.startswith("l ")]
        (meshes / obj.name).write_text("\n".join(lines) + "\n")
    text = URDF.read_text()
    visual = ROBOTS / "meshes" / "franka_panda" / "visual"
    text = text.replace("meshes/franka_panda/visual/", f"{visual}/")
    (workdir / "dual_panda.urdf").write_text(text)
    (workdir / "dual_panda.srdf").write_text(SRDF.read_text())
    return workdir / "dual_panda.urdf"


class MplibPlanner:
    """mplib 0.2.1 (OMPL RRTConnect + FCL + TOPP-RA from Python), one Planner per arm."""

    name = "mplib"

    def __init__(self, workdir: Path, timeout: float, ready: dict[str, float]) -> None:
        import mplib

        self.mplib = mplib
        self.timeout = timeout
        urdf = _clean_urdf_for_mplib(workdir)
        self.planners = {g: mplib.Planner(urdf=str(urdf), srdf=str(urdf.with_suffix(".srdf")),
                                          move_group=link) for g, (link, _) in ARMS.items()}
        first = next(iter(self.planners.values()))
        self.joint_names = list(first.user_joint_names)
        self.ready = np.array([ready.get(n, 0.0) for n in self.joint_names])

    def solve(self, prob: Problem) -> Outcome:
        from mplib.collision_detection import fcl

        planner = self.planners[prob.group]
        for name in list(planner.planning_world.get_object_names()):
            planner.planning_world.remove_object(name)
        for b in prob.boxes:
            x, y, z, w = b["orientation"]
            pose = self.mplib.Pose(p=list(b["position"]), q=[w, x, y, z])
            planner.planning_world.add_object(b["id"], fcl.CollisionObject(fcl.Box(list(b["size"])), pose))
        idx = planner.move_group_joint_indices
        start = time.perf_counter()
        if prob.goal_kind == "joints":
            goal = self.ready.copy()
            goal[idx] = prob.goal_positions
            res = planner.plan_qpos([goal], self.ready.copy(), planning_time=self.timeout)
        else:
            x, y, z, w = prob.goal_orientation
            pose = self.mplib.Pose(p=list(prob.goal_position), q=[w, x, y, z])
            res = planner.plan_pose(pose, self.ready.copy(), planning_time=self.timeout)
        seconds = time.perf_counter() - start
        if res["status"] != "Success":
            return Outcome(False, seconds, error=str(res["status"])[:60])
        ok = seconds <= self.timeout
        return Outcome(ok, seconds, np.asarray(res["position"])[:, : len(idx)], error="" if ok else "over time")


class PybulletPlanningPlanner:
    """pybullet-planning 0.6.1: RRT-Connect with pybullet collision checks, pose goals through
    pybullet's calculateInverseKinematics with random restarts."""

    name = "pybullet_planning"

    def __init__(self, timeout: float, ready: dict[str, float]) -> None:
        import pybullet as p
        import pybullet_planning as pp

        self.p, self.pp = p, pp
        self.timeout = timeout
        # pybullet-planning's modules hold the client id 0 by value: it must be this process's
        # first pybullet connection (run() creates it before the judge).
        self.client = pp.connect(use_gui=False)
        if self.client != 0:
            raise RuntimeError("pybullet-planning needs the first pybullet client of the process")
        self.robot = pp.load_pybullet(str(URDF), fixed_base=True)
        self.ready = ready
        self.names = {text_of(pp.get_joint_name(self.robot, j)): j for j in pp.get_joints(self.robot)}
        for name, value in ready.items():
            if name in self.names:
                pp.set_joint_position(self.robot, self.names[name], value)
        import xml.etree.ElementTree as ET

        links = {text_of(pp.get_link_name(self.robot, link)): link for link in pp.get_links(self.robot)}
        links[text_of(pp.get_link_name(self.robot, pp.BASE_LINK))] = pp.BASE_LINK
        self.disabled = {(links[e.get("link1")], links[e.get("link2")])
                         for e in ET.parse(SRDF).getroot().iter("disable_collisions")
                         if e.get("link1") in links and e.get("link2") in links}
        self.tool = {g: links[link] for g, (link, _) in ARMS.items()}
        self.boxes: list[int] = []
        self.rng = np.random.default_rng(0)

    def _arm_joints(self, group: str) -> list[int]:
        prefix = "left_" if group == "left_arm" else "right_"
        return [self.names[f"{prefix}panda_joint{i}"] for i in range(1, 8)]

    def _ik(self, prob: Problem, joints: list[int], collision_fn: Any, deadline: float) -> np.ndarray | None:
        p, pp = self.p, self.pp
        lower = np.array([pp.get_min_limit(self.robot, j) for j in joints])
        upper = np.array([pp.get_max_limit(self.robot, j) for j in joints])
        movable = pp.get_movable_joints(self.robot)
        column = [movable.index(j) for j in joints]
        seed = np.array(pp.get_joint_positions(self.robot, joints))
        while time.perf_counter() < deadline:
            pp.set_joint_positions(self.robot, joints, seed)
            full = p.calculateInverseKinematics(self.robot, self.tool[prob.group], prob.goal_position,
                                                prob.goal_orientation, maxNumIterations=200,
                                                residualThreshold=1e-5)
            q = np.clip(np.array(full)[column], lower, upper)
            pp.set_joint_positions(self.robot, joints, q)
            pos, _ = pp.get_link_pose(self.robot, self.tool[prob.group])
            if np.linalg.norm(np.array(pos) - prob.goal_position) < 1e-3 and not collision_fn(q):
                return q
            seed = self.rng.uniform(lower, upper)
        return None

    def solve(self, prob: Problem) -> Outcome:
        pp = self.pp
        for b in self.boxes:
            pp.remove_body(b)
        self.boxes = []
        for b in prob.boxes:
            body = pp.create_box(*b["size"])
            pp.set_pose(body, (b["position"], b["orientation"]))
            self.boxes.append(body)
        joints = self._arm_joints(prob.group)
        for name, value in self.ready.items():
            if name in self.names:
                pp.set_joint_position(self.robot, self.names[name], value)
        start_conf = pp.get_joint_positions(self.robot, joints)
        start = time.perf_counter()
        deadline = start + self.timeout
        collision_fn = pp.get_collision_fn(self.robot, joints, obstacles=self.boxes, self_collisions=True,
                                           disabled_collisions=self.disabled)
        if prob.goal_kind == "joints":
            goal = np.asarray(prob.goal_positions)
        else:
            goal = self._ik(prob, joints, collision_fn, deadline)
            pp.set_joint_positions(self.robot, joints, start_conf)
            if goal is None:
                return Outcome(False, time.perf_counter() - start, error="ik")
        path = pp.plan_joint_motion(self.robot, joints, goal, obstacles=self.boxes, self_collisions=True,
                                    disabled_collisions=self.disabled,
                                    max_time=max(1e-3, deadline - time.perf_counter()))
        seconds = time.perf_counter() - start
        pp.set_joint_positions(self.robot, joints, start_conf)
        if path is None:
            return Outcome(False, seconds, error="no path")
        ok = seconds <= self.timeout
        return Outcome(ok, seconds, np.asarray(path), error="" if ok else "over time")

    def close(self) -> None:
        self.pp.disconnect()


# -- the run -----------------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--problems", type=int, default=100, help="problems in the seeded set (default 100)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the problem set (default 0)")
    parser.add_argument("--timeout", type=float, default=1.0, help="time limit per problem, s (default 1)")
    parser.add_argument("--peers", default="mplib,pybullet_planning",
                        help="comma-separated peers to run beside sati ('' for none)")
    parser.add_argument("--judge-step", type=float, default=0.01,
                        help="joint-space spacing of the judged states, rad (default 0.01)")
    parser.add_argument("--suite", default="tabletop,mbm",
                        help="comma-separated problem sets: tabletop (seeded, dual-arm) and mbm "
                             "(MotionBenchMaker Panda, fetched with pip on first use)")
    parser.add_argument("--mbm-per-scenario", type=int, default=100,
                        help="MBM problems per scenario (default 100: all 700)")


def _summary(outcomes: list[Outcome], clearances: list[tuple[float, float]], n: int) -> dict[str, Any]:
    solved = [o for o in outcomes if o.ok]
    free = [min(w, s) >= -1e-3 for (w, s) in clearances]
    lengths = [float(np.sum(np.linalg.norm(np.diff(o.path, axis=0), axis=1))) for o in solved]
    times = [o.seconds for o in outcomes]
    return {
        "problems": n,
        "success_rate": len(solved) / n,
        "collision_free_rate": (sum(free) / len(free)) if free else None,
        "success_and_free_rate": sum(free) / n,
        "planning_time": summarize(times),
        "planning_time_solved": summarize([o.seconds for o in solved]) if solved else None,
        "path_length_rad": {"median": float(np.median(lengths)), "mean": float(np.mean(lengths))} if lengths else None,
        "failures": sorted({o.error for o in outcomes if not o.ok}),
    } | ({"methods": {m: sum(o.method == m for o in solved) for m in ("direct", "rrtconnect")},
          "round_trip_time": summarize([o.wall_seconds for o in solved])}
         if any(o.method for o in outcomes) else {})


def run(args: argparse.Namespace) -> dict[str, Any]:
    """The suites of ``--suite``: the tabletop result's keys at the top level (see
    run_tabletop), the MBM result under ``"mbm"`` (sati.bench.planning_mbm.run_mbm)."""
    from sati.bench.planning_mbm import run_mbm

    suites = [s for s in str(getattr(args, "suite", "tabletop,mbm")).split(",") if s]
    unknown = set(suites) - {"tabletop", "mbm"}
    if unknown:
        raise SystemExit(f"sati bench planning: unknown suite {sorted(unknown)} (tabletop, mbm)")
    result: dict[str, Any] = run_tabletop(args) if "tabletop" in suites else {}
    if "mbm" in suites:
        peers = [p for p in getattr(args, "peers", "mplib,pybullet_planning").split(",") if p]
        result["mbm"] = run_mbm(per_scenario=int(getattr(args, "mbm_per_scenario", 100)),
                                timeout=float(getattr(args, "timeout", 1.0)), peers=peers,
                                judge_step=float(getattr(args, "judge_step", 0.01)))
    return result


def run_tabletop(args: argparse.Namespace) -> dict[str, Any]:
    """Runs every planner on the same seeded problems and judges every path with pybullet.

    SATI runs three ways: as shipped (straight motion tried first, convex link shapes), with
    RRTConnect only, and with RRTConnect only on triangle-mesh (BVH) link shapes, so the convex
    vs BVH choice is measured at equal correctness (the same judge).

    Returns:
        {"problems", "seed", "timeout_s", "judge", "planners": {name: summary}, "vamp"}; each
        summary holds success_rate (solved within the timeout), collision_free_rate (of the
        solved paths, by the judge), planning_time (median_ms, p95_ms, ... over all problems,
        failures counted at their time), path_length_rad, failures.
    """
    import tempfile

    from sati.bench.collision_judge import PybulletJudge, densify
    from sati.core import CoreProcess

    peers = [p for p in getattr(args, "peers", "mplib,pybullet_planning").split(",") if p]
    timeout = float(getattr(args, "timeout", 1.0))
    step = float(getattr(args, "judge_step", 0.01))
    # pybullet-planning only works on pybullet client 0, so it connects before the judge.
    pp_planner = PybulletPlanningPlanner(timeout, {}) if "pybullet_planning" in peers else None
    judge = PybulletJudge(URDF, SRDF)
    results: dict[str, Any] = {}
    with CoreProcess() as core, CoreProcess() as core_bvh, tempfile.TemporaryDirectory() as tmp:
        sati = SatiPlanner(core, timeout)
        ready = core.set_state(named_state="ready")
        problems = make_problems(int(getattr(args, "problems", 100)), seed=int(getattr(args, "seed", 0)), core=core)
        planners: list[Any] = [sati, SatiPlanner(core, timeout, direct=False),
                               SatiPlanner(core_bvh, timeout, direct=False, shape="mesh")]
        if "mplib" in peers:
            planners.append(MplibPlanner(Path(tmp), timeout, ready))
        if pp_planner is not None:
            pp_planner.ready = ready
            planners.append(pp_planner)
        for planner in planners:
            outcomes, clearances = [], []
            for prob in problems:
                out = planner.solve(prob)
                outcomes.append(out)
                if out.ok:
                    judge.set_boxes(prob.boxes)
                    judge.set_state(ready.keys(), ready.values())
                    names = sati.joint_names[prob.group]
                    clearances.append(judge.path_clearance(names, densify(out.path, step),
                                                           moving_prefix=prob.group.split("_")[0] + "_"))
            results[planner.name] = _summary(outcomes, clearances, len(problems))
            if hasattr(planner, "close"):
                planner.close()
        kinds = {k: sum(p.goal_kind == k for p in problems) for k in ("pose", "joints")}
    judge.close()
    return {
        "problems": len(problems),
        "goal_kinds": kinds,
        "seed": int(getattr(args, "seed", 0)),
        "timeout_s": timeout,
        "judge": f"pybullet getClosestPoints on {URDF.name}, unpadded boxes, states {step} rad apart; "
                 "collision-free = distance >= -1 mm",
        "planners": results,
        "vamp": {"published_median_ms": VAMP_PUBLISHED_MEDIAN_MS, "note": "not run: its CMake fetches dependencies"},
    }


def format(result: dict[str, Any]) -> str:
    """Side-by-side tables of the planners, one per suite."""
    from sati.bench.planning_mbm import format_mbm

    parts = [format_tabletop(result)] if "planners" in result else []
    if "mbm" in result:
        parts.append(format_mbm(result["mbm"]))
    return "\n\n".join(parts)


def format_tabletop(result: dict[str, Any]) -> str:
    """A side-by-side table of the planners on the tabletop problems."""
    head = (f"{result['problems']} tabletop problems {result['goal_kinds']}, seed {result['seed']}, "
            f"timeout {result['timeout_s']} s")
    lines = [head, result["judge"], "",
             f"{'planner':<26}{'median ms':>11}{'p95 ms':>10}{'success':>9}{'free':>7}{'path rad':>10}"]
    for name, s in result["planners"].items():
        free = s["collision_free_rate"]
        length = s["path_length_rad"]["median"] if s["path_length_rad"] else float("nan")
        lines.append(f"{name:<26}{s['planning_time']['median_ms']:>11.2f}{s['planning_time']['p95_ms']:>10.1f}"
                     f"{s['success_rate']:>9.0%}{(free if free is not None else float('nan')):>7.0%}{length:>10.2f}")
    lines.append(f"{'vamp (published)':<26}{result['vamp']['published_median_ms']:>11.3f}")
    return "\n".join(lines)
