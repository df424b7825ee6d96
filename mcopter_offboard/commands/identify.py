"""``mcopter-offboard identify``: the autopilot's attitude lag from a ``fly --log`` flight.

Fly a short manoeuvre through the attitude or rates output (``configs/missions/
identify.yaml``: lateral steps that swing the tilt both ways) or any mission, then

    mcopter-offboard identify LOG_DIR [--write VEHICLE.yaml]

fits ``tau y' + y = u(t - d)`` between the tilt commanded and the tilt measured
(:mod:`mcopter_offboard.offboard.log.identify`) and prints ``tau``, ``d`` and the fit; with
``--write`` it sets ``autopilot.attitude_time_constant_s`` = ``tau + d`` in the vehicle
file (the rest of the file, comments included, unchanged).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "identify",
        help="the autopilot's attitude lag from a fly log (into the vehicle file)",
        description="Fit a dead time plus first-order lag between the tilt fly commanded "
        "and the tilt the vehicle flew, from a fly --log directory; --write puts the "
        "effective lag into the vehicle file's autopilot.attitude_time_constant_s.",
    )
    p.add_argument("log_dir", metavar="LOG_DIR", type=Path, help="a fly --log directory")
    p.add_argument("--write", metavar="VEHICLE.yaml", type=Path, help="vehicle file to update")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..config import ConfigError, load_vehicle_file
    from ..offboard.log.identify import fit_flight_log

    npz = args.log_dir / "flight.npz"
    try:
        columns = dict(np.load(npz))
        fit = fit_flight_log(columns)
    except (OSError, ValueError, KeyError) as exc:
        print(f"mcopter-offboard: error: identify {npz}: {exc}", file=sys.stderr)
        return 2
    print(
        f"attitude lag: tau {fit.tau_s:.3f} s + dead time {fit.delay_s:.3f} s = "
        f"{fit.effective_lag_s:.3f} s (R^2 {fit.r2:.4f}, {fit.samples} samples)"
    )
    if args.write is None:
        return 0
    try:
        load_vehicle_file(args.write)  # refuse to edit a file that is not a vehicle file
        text = args.write.read_text(encoding="utf-8")
        args.write.write_text(set_attitude_lag(text, fit.effective_lag_s), encoding="utf-8")
        load_vehicle_file(args.write)
    except (ConfigError, OSError) as exc:
        print(f"mcopter-offboard: error: identify --write: {exc}", file=sys.stderr)
        return 2
    print(f"{args.write}: autopilot.attitude_time_constant_s = {fit.effective_lag_s:.3f}")
    return 0


_KEY = re.compile(r"^(  attitude_time_constant_s:)[^#\n]*?(\s*)(#.*)?$", re.MULTILINE)


def set_attitude_lag(text: str, lag_s: float) -> str:
    """The vehicle YAML ``text`` with ``autopilot.attitude_time_constant_s`` = ``lag_s``:
    the key's value replaced, else the key added under ``autopilot:``, else the section
    appended."""
    value = f"{lag_s:.3f}"
    section = re.search(r"^autopilot:[ \t]*(#.*)?$", text, re.MULTILINE)
    if section is not None:
        body_end = re.search(r"^\S", text[section.end() + 1 :], re.MULTILINE)
        end = section.end() + 1 + (body_end.start() if body_end else len(text))
        body = text[section.end() : end]
        if _KEY.search(body):
            body = _KEY.sub(rf"\g<1> {value}\g<2>\g<3>", body, count=1)
        else:
            body = f"\n  attitude_time_constant_s: {value}" + body
        return text[: section.end()] + body + text[end:]
    return text.rstrip("\n") + f"\nautopilot:\n  attitude_time_constant_s: {value}\n"
