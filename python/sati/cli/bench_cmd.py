"""``sati bench NAME [--json]``: benchmarks that measure SATI beside a named peer."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import sys
from collections.abc import Iterator

#: Benchmark modules under sati.bench; each exposes add_arguments(parser) (optional),
#: run(args) -> dict and format(result) -> str.
BENCHMARKS = ("bridge", "perception", "planning", "timing", "actions", "gui", "tasks")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds ``sati bench NAME``. Only the named benchmark's module is imported (the others pull
    in the engine and pybullet, whose import prints to the terminal of every other command)."""
    bench = subparsers.add_parser("bench", help="run a benchmark (see docs/performance.md)")
    sub = bench.add_subparsers(dest="bench_name", metavar="NAME", required=True)
    argv = sys.argv[1:]
    wanted = argv[1] if len(argv) > 1 and argv[0] == "bench" else None
    for name in BENCHMARKS:
        if name != wanted:
            sub.add_parser(name, help=f"the {name} benchmark (sati bench {name} --help)")
            continue
        try:
            module = importlib.import_module(f"sati.bench.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"sati.bench.{name}":
                continue
            raise
        parser = sub.add_parser(name, help=(module.__doc__ or "").strip().splitlines()[0])
        parser.add_argument("--json", action="store_true", help="print the result as JSON")
        if hasattr(module, "add_arguments"):
            module.add_arguments(parser)
        parser.set_defaults(func=make_runner(module))


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Sends what is written to file descriptor 1 to stderr meanwhile: pybullet's C code prints
    its warnings (a mesh's missing texture) there, which would break ``--json`` output."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def make_runner(module):
    """The command that runs a benchmark module and prints its result (JSON with --json)."""
    def run(args: argparse.Namespace) -> int:
        if args.json:
            with _stdout_to_stderr():
                result = module.run(args)
        else:
            result = module.run(args)
        if args.json:
            json.dump(result, sys.stdout, indent=2)
            sys.stdout.write("\n")
        else:
            print(module.format(result) if hasattr(module, "format") else json.dumps(result, indent=2))
        return 0

    return run
