"""``mcopter-sim``: command-line entry point of the simulator."""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog="mcopter-sim",
        description="Quadrotor simulator with the paper's parameters that speaks MAVLink.",
    )


def main(argv: list[str] | None = None) -> int:
    build_parser().parse_args(argv)
    build_parser().print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
