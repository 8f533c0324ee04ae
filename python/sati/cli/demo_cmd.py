"""``sati demo``: the scripted action repertoire, headless, with each step's outcome and timing."""

from __future__ import annotations

import argparse
import time


def register(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser("demo", help="run the scripted action sequence headless")
    demo.add_argument("--scene", default="default", help="scene name or file (default: default)")
    demo.add_argument("--seed", type=int, default=0, help="randomisation seed (default 0)")
    demo.add_argument("--log", help="write the JSONL session log here")
    demo.add_argument("--gui", action="store_true", help="open pybullet's window (needs a display)")
    demo.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    from sati.engine import Session
    from sati.engine.demo import steps

    failures = 0
    start = time.monotonic()
    with Session(scene=args.scene, seed=args.seed, headless=not args.gui, realtime=args.gui, log_path=args.log) as s:
        print(f"scene {args.scene!r} seed {args.seed}: {len(s.objects())} objects: "
              + ", ".join(f"{o.name} ({o.id})" for o in s.objects()))
        for number, step in enumerate(steps(), 1):
            t0 = time.monotonic()
            try:
                result = step.run(s)
            except LookupError as e:
                print(f"{number:2}. {step.description:42} FAILED  {e}")
                failures += 1
                continue
            wall = time.monotonic() - t0
            if result is None:
                print(f"{number:2}. {step.description:42} ok      {wall:5.1f} s")
            elif result.ok:
                t = result.timings
                print(f"{number:2}. {step.description:42} ok      {wall:5.1f} s  (arm {result.arm}, "
                      f"plan {t.get('plan_s', 0):.2f} s, execute {t.get('execute_s', 0):.1f} s, "
                      f"{result.attempts} planning attempts)")
            else:
                failures += 1
                print(f"{number:2}. {step.description:42} FAILED  {result.error.code}: {result.error.message}")
        print(f"{'all steps succeeded' if failures == 0 else f'{failures} steps failed'} "
              f"in {time.monotonic() - start:.1f} s; final state: {s.state.value}")
    return 0 if failures == 0 else 1
