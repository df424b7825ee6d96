"""``mcopter-offboard``: command-line entry point.

Each sub-command lives in ``mcopter_offboard.commands.<name>`` and exposes
``add_parser(subparsers) -> None`` and ``run(args) -> int``. Expected failures
(:class:`~mcopter_offboard.config.ConfigError`, link errors) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = ("selfcheck", "demo", "simulate", "fly", "plot", "identify")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mcopter-offboard",
        description="Motor-algebra offboard controller for PX4 / ArduPilot multicopters.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"mcopter_offboard.commands.{name}")
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    from .config import ConfigError

    try:
        return int(args.run(args))
    except ConfigError as exc:
        print(f"mcopter-offboard: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
