"""``sati replay LOG``: gives a session log's commands to a new session with the same scene and seed."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    replay = subparsers.add_parser("replay", help="replay a JSONL session log")
    replay.add_argument("log", help="a session log written by Session(log_path=...) or sati demo --log")
    replay.add_argument("--session", type=int, default=-1,
                        help="which session of the file to replay: 0 the first, -1 the last (default)")
    replay.set_defaults(func=_replay)


def _replay(args: argparse.Namespace) -> int:
    from sati.engine import Session
    from sati.engine.session_log import LogError, read_log

    try:
        header, commands = read_log(args.log, args.session)
    except LogError as e:
        print(f"sati replay: {e}")
        return 2
    failures = 0
    with Session(scene=header.get("scene", "default"), seed=int(header.get("seed", 0))) as s:
        for number, command in enumerate(commands, 1):
            action, cargs = command["action"], dict(command["args"])
            if action == "stop" or "during" in cargs:
                print(f"{number:2}. {action} (interruption; not replayed)")
                continue
            if action == "reset_scene":
                s.reset_scene()
                print(f"{number:2}. reset the scene")
                continue
            try:
                result = s.start(action, **cargs).result()
            except (TypeError, ValueError) as e:
                print(f"{number:2}. {action} {cargs}: cannot replay: {e}")
                failures += 1
                continue
            status = "ok" if result.ok else f"FAILED {result.error.code}: {result.error.message}"
            failures += 0 if result.ok else 1
            print(f"{number:2}. {action} {cargs}: {status}")
    return 0 if failures == 0 else 1
