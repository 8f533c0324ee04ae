"""The ``sati`` command line: one subcommand module per area (``sati <command> --help``)."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from sati.errors import CoreError
from sati.version import __version__

#: Subcommand modules under sati.cli; each exposes register(subparsers), which adds its parser
#: and sets ``func`` (args -> exit code) as the parser default.
COMMANDS = ("core_cmd", "perceive_cmd", "bench_cmd", "demo_cmd", "replay_cmd", "run_cmd")


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with every subcommand that is installed."""
    parser = argparse.ArgumentParser(prog="sati", description="SATI: supervised-autonomy telemanipulation interface")
    parser.add_argument("--version", action="version", version=f"sati {__version__}")
    parser.add_argument("--log-level", default="warning", choices=["debug", "info", "warning", "error"],
                        help="Python log level (default: warning)")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"sati.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"sati.cli.{name}":
                continue  # that area is not part of this build
            raise
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sati`` console script; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(levelname)s %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except CoreError as e:
        print(f"sati: {e.code}: {e.message}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("sati: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
