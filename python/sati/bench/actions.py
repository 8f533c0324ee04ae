"""Actions judged by ground truth: per action, attempted / claimed ok / true ok / false
successes / refused by code / median time, over seeded scenes (the simulator's true poses
judge every result with the engine's own tolerances)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sati.bench.action_judge import Judge, true_name, true_pose
from sati.bench.actions_tool import footprint_radius, tool_target
from sati.engine.footprint import half_extent_along

#: Refusals and failures for a correct reason: not counted against the success rate.
CORRECT_REFUSALS = frozenset({"unreachable", "target_off_table", "target_occupied", "too_wide", "invalid_target",
                              "nothing_to_undo", "no_free_spot"})
#: Smallest gap from a chosen place or push target to any other perceived object (m).
TARGET_GAP = 0.09
#: Half the width of the pushing hand across the push (the Panda hand, fingers side by side) (m) ...
HAND_SWEEP = 0.11
#: ... of its closed fingertips alone (m) ...
FINGER_SWEEP = 0.03
#: ... which alone pass objects lower than this: the palm's underside is 3.7 cm above the tool
#: point, which runs 2 cm above the table (engine offsets ``push_height``), less a margin (m).
PALM_CLEARANCE = 0.05
#: How far a use as a tool pushes its target (m).
TOOL_DISTANCE = 0.10
#: How far behind the pushed object the pusher reaches at the start: the engine's standoff
#: (3 cm), the closed fingertips (1.2 cm) and the back half of the palm (3.2 cm), plus 1 cm (m).
PUSHER_BEHIND = 0.085


def _segment_distance(p: Any, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from point ``p`` to the segment a-b in the plane (m)."""
    ab, ap = b - a, np.asarray(p, dtype=float) - a
    t = min(max(float(ap @ ab) / max(float(ab @ ab), 1e-12), 0.0), 1.0)
    return float(np.linalg.norm(ap - t * ab))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", default="default,far_reach",
                        help="comma-separated scene names (default: default,far_reach; 'random' when the "
                             "simulation has the generator)")
    parser.add_argument("--seeds", type=int, default=10, help="seeds per scene (default 10)")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")


@dataclass
class Record:
    """One judged action."""

    scene: str
    seed: int
    action: str
    claimed_ok: bool
    true_ok: bool
    code: str | None
    seconds: float
    why: str = ""


class Episode:
    """One scene and seed: a fixed repertoire on whatever objects the scene has."""

    def __init__(self, session: Any, scene: str, seed: int) -> None:
        self.s = session
        self.scene, self.seed = scene, seed
        self.rng = np.random.default_rng(seed)
        table = session.world.table
        self.judge = Judge(session.sim, session.params.verify, table_z=table.height if table else 0.75)
        self.records: list[Record] = []
        self.stacked: set[str] = set()  # ids of an object stacked on another and of its base

    def act(self, action: str, args: dict[str, Any], verdict: Callable[[], str | None]) -> bool:
        """Runs one action and judges it; returns whether the engine claimed success."""
        start = time.monotonic()
        result = self.s.start(action, **args).result()
        seconds = time.monotonic() - start
        problem = verdict() if result.ok else None
        self.records.append(Record(self.scene, self.seed, action, result.ok, result.ok and problem is None,
                                   None if result.ok else result.error.code, seconds,
                                   problem or ("" if result.ok else result.error.message)))
        return result.ok

    def skip(self, action: str, code: str, why: str) -> None:
        self.records.append(Record(self.scene, self.seed, action, False, False, code, 0.0, why))

    # -- choosing targets ------------------------------------------------------------------------

    def free_spot(self, side: str, yaw: float) -> tuple[float, float] | None:
        """A random place target on the held arm's side, free by the engine's own checks and
        TARGET_GAP from every perceived object."""
        sign = 1.0 if side == "left" else -1.0
        spots = [(x, sign * y) for x in np.arange(0.42, 0.72, 0.04) for y in np.arange(0.04, 0.40, 0.04)]
        self.rng.shuffle(spots)
        for x, y in spots:
            if min((math.dist((x, y), o.position[:2]) for o in self.s.objects()), default=1.0) < TARGET_GAP:
                continue
            if self.s.feasibility("place", x=float(x), y=float(y), yaw=yaw)[0]:
                return float(x), float(y)
        return None

    def push_target(self, obj: Any, distance: float, sweep: Callable[[Any], float]) -> tuple[float, float] | None:
        """A target ``distance`` from the object, on the table, clear of the others, and with a
        clear way: no other object ``o`` within ``sweep(o)`` (half the width of the part of the
        pusher at its height) of the line from behind the object, where the pusher starts, to
        the target — an operator does not ask for a push through another object."""
        angles = self.rng.permutation(8) * math.pi / 4
        table = self.s.world.table
        others = [o for o in self.s.objects() if o.id != obj.id]
        for a in angles:
            u = np.array([math.cos(a), math.sin(a)])
            x, y = obj.position[0] + distance * u[0], obj.position[1] + distance * u[1]
            if table is None or not table.contains(x, y, 0.06):
                continue
            if min((math.dist((x, y), o.position[:2]) for o in others), default=1.0) < TARGET_GAP:
                continue
            behind = np.array(obj.position[:2]) - u * (half_extent_along(obj, u) + PUSHER_BEHIND)
            if all(_segment_distance(o.position[:2], behind, np.array([x, y])) >= sweep(o) + footprint_radius(o)
                   for o in others):
                return float(x), float(y)
        return None

    # -- the repertoire ---------------------------------------------------------------------------

    def pick(self, obj: Any) -> str | None:
        """Picks ``obj``; returns its true name when the engine says it holds it."""
        name = true_name(self.s.sim, obj)
        return name if self.act("pick", {"id": obj.id}, lambda: self.judge.held(name)) else None

    def place(self, name: str) -> bool:
        held = self.s.held
        hand = self.s.motion.holding()
        if held is None or hand is None:
            return False
        yaw = float(self.rng.uniform(-1.2, 1.2))
        spot = self.free_spot(hand[0], yaw)
        if spot is None:
            self.skip("place", "no_free_spot", "no free place target was found")
            return False
        return self.act("place", {"x": spot[0], "y": spot[1], "yaw": yaw},
                        lambda: self.judge.placed(name, spot[0], spot[1], yaw))

    def undo_put(self, name: str) -> None:
        """Undo of a place or a stack: the object in the hand again."""
        self.act("undo", {}, lambda: self.judge.held(name))

    def run(self) -> list[Record]:
        """pick A, place A, undo (A in the hand again), stack A on B, push C, undo (C back),
        pick a stick, use it on D, undo (D back), place the stick."""
        objects = [o for o in self.s.objects() if min(o.size[:2]) < self.s.params.motion.max_grasp_width]
        order = list(self.rng.permutation(len(objects)))
        sticks = [o for o in objects if "stick" in o.name]
        others = [objects[i] for i in order if "stick" not in objects[i].name]
        if len(others) >= 1:
            self.pick_place_stack(others[0], others[1] if len(others) >= 2 else None)
        if len(others) >= 3:
            self.push(others[2:])  # not A or B: they may be stacked
        if sticks and others:
            self.tool(sticks[0], [o for o in others[2:][::-1] + others[:2] if o.id not in self.stacked])
        return self.records

    def pick_place_stack(self, obj: Any, base: Any | None) -> None:
        name = self.pick(obj)
        if name is None:
            return
        if self.place(name):
            self.undo_put(name)  # in the hand again
        if self.s.held is None:
            return
        base = self.current(base) if base is not None else None
        if base is None:
            self.place(name)
            return
        base_name = true_name(self.s.sim, base)
        stacked = self.act("stack", {"on_id": base.id, "orientation": int(self.rng.integers(0, 2))},
                           lambda: self.judge.stacked(name, base_name))
        if stacked or self.s.held is None:
            # A stack that failed after the release (the arm could not get back to ready) may
            # have left the object on its base all the same: neither is pushed later.
            self.stacked |= {obj.id, base.id}
        if self.s.held is not None:
            self.place(name)

    def push(self, candidates: list[Any]) -> None:
        """Pushes the first of ``candidates`` that has a clear way 8 cm in some direction."""
        def hand_sweep(o: Any) -> float:
            return HAND_SWEEP if o.size[2] > PALM_CLEARANCE else FINGER_SWEEP

        chosen = self.first_with_way(candidates, 0.08, hand_sweep)
        if chosen is None:
            self.skip("push", "no_free_spot", "no object with a clear way for a push")
            return
        obj, target = chosen
        name = true_name(self.s.sim, obj)
        before = true_pose(self.s.sim, name)
        if self.act("push", {"id": obj.id, "x": target[0], "y": target[1]},
                    lambda: self.judge.pushed(name, (before.x, before.y), *target)):
            self.act("undo", {}, lambda: self.judge.back(name, before))

    def first_with_way(self, candidates: list[Any], distance: float,
                       sweep: Callable[[Any], float]) -> tuple[Any, tuple[float, float]] | None:
        """(object as perceived now, push target) for the first candidate with a clear way."""
        for obj in candidates:
            obj = self.current(obj)
            target = self.push_target(obj, distance, sweep) if obj is not None else None
            if target is not None:
                return obj, target
        return None

    def tool(self, stick: Any, candidates: list[Any]) -> None:
        stick = self.current(stick)
        stick_name = self.pick(stick) if stick is not None else None
        if stick_name is None:
            return
        now = [c for c in (self.current(o) for o in candidates) if c is not None]
        def feasible(obj: Any, x: float, y: float) -> bool:
            return self.s.feasibility("use_as_tool", target_id=obj.id, x=x, y=y)[0]

        chosen = tool_target(stick, now, self.s.objects(), self.s.world.table, self.rng, TOOL_DISTANCE, feasible)
        if chosen is not None:
            target_obj, goal = chosen
            name = true_name(self.s.sim, target_obj)
            before = true_pose(self.s.sim, name)
            if self.act("use_as_tool", {"target_id": target_obj.id, "x": goal[0], "y": goal[1]},
                        lambda: self.judge.pushed(name, (before.x, before.y), *goal)):
                self.act("undo", {}, lambda: self.judge.back(name, before))
        else:
            self.skip("use_as_tool", "no_free_spot", "no object with a clear way for a tool push")
        if self.s.held is not None:
            self.place(stick_name)

    def current(self, obj: Any) -> Any:
        """The object as perceived now (ids are stable), or None."""
        return next((o for o in self.s.objects() if o.id == obj.id), None)


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Runs the repertoire on every scene x seed; returns the per-action summary."""
    from sati.engine import Session

    records: list[Record] = []
    scenes = [s.strip() for s in args.scenes.split(",") if s.strip()]
    episodes = 0
    for scene in scenes:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            with Session(scene=scene, seed=seed) as session:
                records.extend(Episode(session, scene, seed).run())
                episodes += 1
    return summarize(records, scenes, episodes)


def summarize(records: list[Record], scenes: list[str], episodes: int) -> dict[str, Any]:
    by_action: dict[str, list[Record]] = defaultdict(list)
    for r in records:
        by_action[r.action].append(r)
    actions = {}
    for action, rs in by_action.items():
        refused = Counter(r.code for r in rs if not r.claimed_ok)
        counted = [r for r in rs if r.claimed_ok or r.code not in CORRECT_REFUSALS]
        true_ok = sum(r.true_ok for r in rs)
        actions[action] = {
            "attempted": len(rs),
            "claimed_ok": sum(r.claimed_ok for r in rs),
            "true_ok": true_ok,
            "false_successes": sum(r.claimed_ok and not r.true_ok for r in rs),
            "refused": dict(refused),
            "true_success_rate": true_ok / len(counted) if counted else None,
            "median_s": float(np.median([r.seconds for r in rs if r.seconds > 0])) if any(r.seconds for r in rs)
            else None,
        }
    false = [{"scene": r.scene, "seed": r.seed, "action": r.action, "why": r.why}
             for r in records if r.claimed_ok and not r.true_ok]
    failures = [{"scene": r.scene, "seed": r.seed, "action": r.action, "code": r.code, "why": r.why}
                for r in records if not r.claimed_ok]
    return {"scenes": scenes, "episodes": episodes, "actions": actions, "false_successes": false,
            "failures": failures, "records": [dataclasses.asdict(r) for r in records]}


def merge(results: list[dict[str, Any]]) -> dict[str, Any]:
    """One summary of several runs (e.g. run side by side on disjoint seeds)."""
    records = [Record(**r) for result in results for r in result["records"]]
    scenes = sorted({s for result in results for s in result["scenes"]})
    return summarize(records, scenes, sum(result["episodes"] for result in results))


def format(result: dict[str, Any]) -> str:
    lines = [(f"{result['episodes']} episodes over scenes {', '.join(result['scenes'])}; judged by the "
             "simulator's true poses"),
             f"{'action':12} {'tried':>5} {'claimed':>7} {'true':>5} {'false':>5} {'rate':>6} {'median s':>8}  refused"]
    for action, e in result["actions"].items():
        rate = "-" if e["true_success_rate"] is None else f"{e['true_success_rate']:.0%}"
        median = "-" if e["median_s"] is None else f"{e['median_s']:.1f}"
        refused = ", ".join(f"{k}: {v}" for k, v in e["refused"].items()) or "-"
        lines.append(f"{action:12} {e['attempted']:5} {e['claimed_ok']:7} {e['true_ok']:5} "
                     f"{e['false_successes']:5} {rate:>6} {median:>8}  {refused}")
    for f in result["false_successes"]:
        lines.append(f"FALSE SUCCESS {f['scene']} seed {f['seed']} {f['action']}: {f['why']}")
    return "\n".join(lines)
