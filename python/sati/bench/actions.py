"""Per action type: time to perceive, to plan and to execute (simulated), and the success rate,
over N seeded scenes running the scripted demo sequence (sati.engine.demo)."""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from typing import Any

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=5, help="number of seeded scenes (default 5)")
    parser.add_argument("--scene", default="default", help="scene name (default: default)")


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Runs the demo on seeds 0..N-1; returns per-action medians and success rates."""
    from sati.engine import Session
    from sati.engine.demo import steps

    per_action: dict[str, list[dict[str, float]]] = defaultdict(list)
    outcomes: dict[str, list[bool]] = defaultdict(list)
    perceive_s: list[float] = []
    for seed in range(args.scenes):
        with Session(scene=args.scene, seed=seed) as s:
            for step in steps():
                t0 = time.monotonic()
                try:
                    result = step.run(s)
                except LookupError:
                    outcomes["lookup"].append(False)
                    continue
                if result is None:
                    perceive_s.append(time.monotonic() - t0)
                    continue
                outcomes[result.action].append(result.ok)
                if result.ok:
                    per_action[result.action].append(result.timings)
    summary: dict[str, Any] = {"scenes": args.scenes, "perceive_median_s": float(np.median(perceive_s)) if perceive_s else None,
                               "actions": {}}
    for action, oks in outcomes.items():
        timings = per_action.get(action, [])
        entry: dict[str, Any] = {"runs": len(oks), "success_rate": sum(oks) / len(oks)}
        for key in ("perceive_s", "plan_s", "execute_s", "total_s"):
            values = [t[key] for t in timings if key in t]
            entry[f"{key[:-2]}_median_s"] = float(np.median(values)) if values else None
        summary["actions"][action] = entry
    return summary


def format(result: dict[str, Any]) -> str:
    lines = [f"{result['scenes']} scenes; perceive (capture + segment) median {result['perceive_median_s']:.2f} s",
             f"{'action':12} {'runs':>4} {'success':>8} {'plan med':>9} {'exec med':>9} {'total med':>10}  (s)"]
    for action, e in result["actions"].items():
        def f(v: float | None) -> str:
            return f"{v:9.2f}" if v is not None else "        -"
        lines.append(f"{action:12} {e['runs']:4} {e['success_rate']:8.0%} {f(e['plan_median_s'])} "
                     f"{f(e['execute_median_s'])} {f(e['total_median_s']):>10}")
    return "\n".join(lines)
