"""``mcopter-offboard demo``: the main job (until the flight demo lands: the self-check)."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the main job: fly the paper scenario over loopback")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..selfcheck import run_selfcheck

    return run_selfcheck()
