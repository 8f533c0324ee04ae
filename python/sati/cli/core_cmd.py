"""``sati core ping`` and ``sati core serve``."""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

from sati.core import Core, CoreProcess, find_core_binary

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5757"


def register(subparsers: argparse._SubParsersAction) -> None:
    core = subparsers.add_parser("core", help="talk to or run the C++ core")
    sub = core.add_subparsers(dest="core_command", metavar="SUBCOMMAND", required=True)

    ping = sub.add_parser("ping", help="round-trip latency to a core")
    ping.add_argument("--endpoint", help="a running core (default: start a private one)")
    ping.add_argument("--count", type=_positive_int, default=10, help="number of pings (default 10)")
    ping.add_argument("--timeout", type=float, default=5.0, help="seconds per request (default 5)")
    ping.set_defaults(func=_ping)

    serve = sub.add_parser("serve", help="run the core in the foreground (for remote clients)")
    serve.add_argument("--endpoint", default=DEFAULT_ENDPOINT, help=f"endpoint to bind (default {DEFAULT_ENDPOINT})")
    serve.add_argument("--allow-remote", action="store_true", help="allow a non-loopback address")
    serve.add_argument("--core-log-level", default="info", choices=["debug", "info", "warn", "error"])
    serve.set_defaults(func=_serve)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _ping(args: argparse.Namespace) -> int:
    client = Core.connect(args.endpoint, timeout=args.timeout) if args.endpoint else CoreProcess(timeout=args.timeout)
    with client:
        where = args.endpoint or f"a private core ({client.endpoint})"
        samples = []
        for _ in range(args.count):
            start = time.perf_counter()
            client.ping()
            samples.append((time.perf_counter() - start) * 1e6)
        print(f"sati-core {client.info['core_version']} (protocol {client.info['protocol_version']}) at {where}")
        print(f"ping: {args.count} round trips, median {statistics.median(samples):.0f} us, "
              f"min {min(samples):.0f} us, max {max(samples):.0f} us")
    return 0


def _serve(args: argparse.Namespace) -> int:
    binary = find_core_binary()
    command = [str(binary), "--endpoint", args.endpoint, "--log-level", args.core_log_level]
    if args.allow_remote:
        command.append("--allow-remote")
    sys.stdout.flush()
    os.execv(str(binary), command)  # the core becomes this process: signals reach it directly
    return 0  # not reached
