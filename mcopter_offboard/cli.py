"""``mcopter-offboard``: command-line entry point."""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mcopter-offboard",
        description="Motor-algebra offboard controller for PX4 / ArduPilot multicopters.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("selfcheck", help="check the motor algebra against its own laws")
    sub.add_parser("demo", help="the main job (for now: the algebra self-check)")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    if args.command in ("selfcheck", "demo"):
        from .selfcheck import run_selfcheck

        return run_selfcheck()
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
