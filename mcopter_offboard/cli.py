"""``mcopter-offboard``: command-line entry point.

Each sub-command lives in ``mcopter_offboard.commands.<name>`` and exposes
``add_parser(subparsers) -> None`` and ``run(args) -> int``. Expected failures
(:class:`~mcopter_offboard.config.ConfigError`, link errors) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import NoReturn

#: Exit code of a bad command line, as of any other bad input.
EXIT_USAGE = 2


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``mcopter-offboard: error: ...``, and
    exit 2 (argparse prints its usage block first). ``add_subparsers`` makes every
    sub-command's parser of this class too."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(EXIT_USAGE, f"mcopter-offboard: error: {text} (see {self.prog} --help)\n")


def nonempty_path(text: str) -> Path:
    """argparse type: a path, refused when empty (``Path('')`` is the current directory)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path (give a file or directory name)")
    return Path(text)


def seed(text: str) -> int:
    """argparse type: a random seed, an integer 0 .. 2^64 - 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"{text!r}: a seed is 0 .. 2^64 - 1")
    return value


#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = ("selfcheck", "demo", "simulate", "fly", "plot", "identify", "montecarlo", "tune")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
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
