"""Goal-directed sequences: the seeded task suite, judged by the simulator's truth, with the
operator's interactions against the clicks of the manual path for the same actions."""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import defaultdict
from typing import Any

#: Clicks of the manual GUI path per action (docs/gui.md): pick = object, Pick, Confirm;
#: place = Place, drag the target, Confirm; stack = Stack, click the base, Confirm. Turning the
#: target's yaw or choosing the stack orientation would add one more; not counted.
MANUAL_CLICKS = {"pick": 3, "place": 3, "stack": 3}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tasks", type=int, default=30, help="number of seeded tasks (default 30)")
    parser.add_argument("--scene", default=None, help="scene (default: random when available, else default)")
    parser.add_argument("--first-seed", type=int, default=0, help="seed of the first task (default 0)")
    parser.add_argument("--kind", action="append", default=None,
                        help="only this goal kind (repeatable; default: every kind in turn)")


def _scene(requested: str | None) -> str:
    if requested:
        return requested
    try:
        from sati.sim.scene_generator import RANDOM_SCENE
    except ModuleNotFoundError:
        return "default"
    return RANDOM_SCENE


def run_task(session: Any, kinds: list[str], first: int, seed: int) -> dict[str, Any]:
    """One task: state the goal, confirm the whole sequence (again after each repair), judge."""
    from sati.tasks import Suggester, TaskRunner, perceived
    from sati.tasks.suite import goal_for, graspable
    from sati.tasks.truth import match_bodies, true_layout

    layout, _ = perceived(session)
    bodies = match_bodies(session, layout)
    suggester = Suggester(session)
    cold_s = _timed(suggester.suggest)
    goal = goal_for(kinds, first, layout, graspable(session, layout), seed)
    started = time.monotonic()
    runner = TaskRunner(session, goal)
    plan_s = time.monotonic() - started
    first_plan = runner.plan
    while runner.status == "awaiting_confirmation" and runner.confirmations < 4:
        runner.confirm_all()
    wall = time.monotonic() - started
    truth = true_layout(session, bodies, layout)
    refresh_s = _timed(suggester.suggest)
    executed = runner.executed
    return {
        "kind": goal.kind, "seed": seed, "goal": goal.describe(layout), "completed": goal.satisfied(truth),
        "claimed": runner.status == "done", "status": runner.status, "note": runner.note,
        "final_plan_reason": runner.plan.reason,
        "planned_steps": len(first_plan.steps), "first_plan_reason": first_plan.reason,
        "steps": len(executed), "verified": sum(e.verified for e in executed),
        "unconfirmed": sum(not (1 <= e.confirmation <= runner.confirmations) for e in executed),
        "interactions": runner.interactions,
        "manual_clicks": sum(MANUAL_CLICKS[e.step.action] for e in executed if e.ok),
        "repairs": runner.repairs, "wall_s": wall, "plan_s": plan_s, "objects": len(layout.objects),
        "suggest_cold_s": cold_s, "suggest_refresh_s": refresh_s,
    }


def _timed(call: Any) -> float:
    started = time.monotonic()
    call()
    return time.monotonic() - started


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Runs the suite; one Session per seed, all on one sati-core. The goal kind of seed s is
    the (s mod 6)-th, or the next one the scene can host."""
    from sati.core import CoreProcess
    from sati.engine import Session
    from sati.tasks.suite import MAKERS

    scene = _scene(args.scene)
    kinds = args.kind or list(MAKERS)
    unknown = [k for k in kinds if k not in MAKERS]
    if unknown:
        raise SystemExit(f"unknown goal kind {', '.join(unknown)}; one of {', '.join(MAKERS)}")
    tasks: list[dict[str, Any]] = []
    skipped: list[dict[str, Any]] = []
    with CoreProcess() as core:
        for i in range(args.tasks):
            seed = args.first_seed + i
            with Session(scene=scene, seed=seed, core=core) as s:
                try:
                    tasks.append(run_task(s, kinds, seed % len(kinds), seed))
                except ValueError as e:  # a scene without the objects any goal needs: no task
                    skipped.append({"seed": seed, "reason": str(e)})
                    continue
            # one JSON line per task as it ends: a long run that is cut short keeps its figures
            print("task " + json.dumps(tasks[-1]), file=sys.stderr, flush=True)
    return {"scene": scene, "tasks": tasks, "skipped_seeds": skipped, "kinds": _per_kind(tasks),
            "total": _totals(tasks)}


def _totals(tasks: list[dict[str, Any]]) -> dict[str, Any]:
    interactions = sum(t["interactions"] for t in tasks)
    manual = sum(t["manual_clicks"] for t in tasks)
    steps = sum(t["steps"] for t in tasks)
    return {"tasks": len(tasks), "completed": sum(t["completed"] for t in tasks),
            "completed_rate": sum(t["completed"] for t in tasks) / max(len(tasks), 1),
            "steps": steps, "verified": sum(t["verified"] for t in tasks),
            "unconfirmed": sum(t["unconfirmed"] for t in tasks),
            "interactions": interactions, "manual_clicks": manual,
            "interaction_ratio": manual / max(interactions, 1),
            "wall_median_s": statistics.median(t["wall_s"] for t in tasks) if tasks else 0.0,
            **{f"{key}_median_s": statistics.median(v) if (v := [t[key] for t in tasks if key in t]) else None
               for key in ("plan_s", "suggest_cold_s", "suggest_refresh_s")}}


def _per_kind(tasks: list[dict[str, Any]]) -> dict[str, Any]:
    by_kind: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for t in tasks:
        by_kind[t["kind"]].append(t)
    return {kind: _totals(ts) for kind, ts in by_kind.items()}


def format(result: dict[str, Any]) -> str:
    lines = [f"scene {result['scene']}: {result['total']['tasks']} tasks, judged by the simulator's true poses",
             (f"{'kind':15} {'done':>6} {'steps':>6} {'verified':>9} {'unconf':>7} {'interact':>9} "
              f"{'by hand':>8} {'ratio':>6} {'wall med':>9}")]
    for kind, k in [*result["kinds"].items(), ("total", result["total"])]:
        lines.append(f"{kind:15} {k['completed']:>3}/{k['tasks']:<2} {k['steps']:6} {k['verified']:9} "
                     f"{k['unconfirmed']:7} {k['interactions']:9} {k['manual_clicks']:8} "
                     f"{k['interaction_ratio']:5.1f}x {k['wall_median_s']:8.1f}s")
    t = result["total"]
    lines.append(f"planning median {_ms(t['plan_s_median_s'])}; suggestions: first (no cache) median "
                 f"{_ms(t['suggest_cold_s_median_s'])}, refresh after the task (cache) median {_ms(t['suggest_refresh_s_median_s'])}")
    return "\n".join(lines)


def _ms(seconds: float | None) -> str:
    return "-" if seconds is None else f"{seconds * 1000:.0f} ms"
