"""``mcopter-offboard selfcheck``: the motor algebra checked against its own laws."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("selfcheck", help="check the motor algebra against its own laws")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..selfcheck import run_selfcheck

    return run_selfcheck()
