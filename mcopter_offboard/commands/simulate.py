"""``mcopter-offboard simulate``: fly one scenario in-process and write metrics, series, figures.

Writes into ``--out DIR``:

- ``metrics.json``: the metrics of :mod:`mcopter_offboard.metrics` (non-finite -> null)
  and, under ``run``, the controller, scenario, vehicle, seed and rates;
- ``timeseries.npz``: every column of the flight log (:data:`~mcopter_offboard.harness.COLUMNS`
  plus the controller's ``diag_*`` internals), one row per controller instant;
- ``columns.json``: name -> shape, unit and meaning (frames) of every column;
- ``fig3_disturbance.png`` ... ``fig7_rotor_speeds.png``: the paper's Figs. 3-7.

Exit codes: see :data:`EPILOG` (``mcopter-offboard simulate --help``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..cli import nonempty_path, seed
from .outdir import make_out_dir

if TYPE_CHECKING:
    from ..harness import FlightLog

EPILOG = """\
exit codes:
  0  flown; metrics.json, timeseries.npz, columns.json and the figures written
  1  the vehicle crashed (all the files are still written, to look at) or the
     controller faulted (nothing written)
  2  bad input: unreadable or invalid YAML, unknown controller, bad --out,
     --output / --autopilot not one of their values
"""

#: exit code of a flight that crashed or whose controller faulted
EXIT_FLIGHT_FAILED = 1


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="fly a scenario in-process: metrics.json, time series and the paper's figures",
        description="Fly a scenario in-process (no MAVLink) and write metrics.json, the\n"
        "time series and the paper's figures into --out.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--config",
        required=True,
        type=nonempty_path,
        help="vehicle YAML, e.g. configs/paper_quad.yaml",
    )
    p.add_argument(
        "--scenario", required=True, type=nonempty_path, help="scenario YAML (configs/scenarios/)"
    )
    p.add_argument("--controller", default="motor_sta", help="controller name (default motor_sta)")
    p.add_argument("--out", required=True, type=nonempty_path, help="output directory (created)")
    p.add_argument(
        "--seed", type=seed, default=0, help="seed of turbulence and sensor noise (0 .. 2^64 - 1)"
    )
    p.add_argument(
        "--output",
        default=None,
        help="fly the law through the autopilot's attitude or rates loop in-process "
        "(attitude | rates; default: the law's rotor speeds straight to the rotors)",
    )
    p.add_argument(
        "--autopilot",
        default=None,
        help="whose simulated cascade follows --output (px4 | ardupilot; default px4)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(run=run)


def _error(message: str) -> int:
    print(f"mcopter-offboard simulate: error: {message}", file=sys.stderr)
    return 2


def _column_docs(columns: dict) -> dict[str, dict[str, str]]:
    from ..harness import COLUMNS

    docs = {}
    for name, arr in columns.items():
        shape, unit, meaning = COLUMNS.get(name, (str(arr.shape[1:]), "", "controller internal"))
        docs[name] = {"shape": shape, "unit": unit, "meaning": meaning}
    return docs


def summary_line(metrics: dict, run: dict) -> str:
    """One line: controller, scenario and the headline metrics."""

    def mm(key: str) -> str:
        v = metrics[key]
        return "n/a" if v is None else f"{1000.0 * v:.2f} mm"

    rec = metrics["recovery_time_s"]
    via = f" through {run['through']}" if "through" in run else ""
    return (
        f"{run['controller']}{via} on {run['scenario']} (seed {run['seed']}): "
        f"rmse {mm('rmse_position_m')}, max after 10 s {mm('max_error_after_perturbation_m')}, "
        f"recovery {'never' if rec is None else f'{rec:.2f} s'}, "
        f"saturation {100.0 * metrics['saturation_fraction']:.1f} %, "
        f"max rotor {metrics['max_rotor_speed_rad_s']:.0f} rad/s"
        f"{', CRASHED' if metrics['crashed'] else ''}"
    )


def run(args: argparse.Namespace) -> int:
    from ..config import load_scenario, load_vehicle_file
    from ..control.registry import make_controller, unknown_controller
    from ..harness import Through, run_closed_loop
    from ..metrics import compute_metrics

    through = None
    if args.output is None and args.autopilot is not None:
        return _error("--autopilot: needs --output attitude | rates")
    if args.output is not None:
        try:
            through = Through(args.output, args.autopilot or "px4")
        except ValueError as exc:
            return _error(str(exc))
    vehicle_file = load_vehicle_file(args.config)
    scenario = load_scenario(args.scenario)
    if (unknown := unknown_controller(args.controller)) is not None:
        return _error(f"--controller: {unknown}")
    out = Path(args.out)
    if (why := make_out_dir(out)) is not None:
        return _error(why)
    controller = make_controller(args.controller, vehicle_file, scenario.controller_rate_hz)
    try:
        log = run_closed_loop(vehicle_file, scenario, controller, seed=args.seed, through=through)
    except ValueError as exc:  # the controller refused a state (NaN ...): a fault, not a setpoint
        print(f"mcopter-offboard simulate: controller fault: {exc}", file=sys.stderr)
        return EXIT_FLIGHT_FAILED
    metrics = compute_metrics(log).to_json_dict()
    run_info = log.meta()
    (out / "metrics.json").write_text(json.dumps({**metrics, "run": run_info}, indent=2) + "\n")
    log.save_npz(out / "timeseries.npz")
    (out / "columns.json").write_text(json.dumps(_column_docs(log.columns()), indent=2) + "\n")
    if not args.no_figures:
        from ..figures import write_figures

        write_figures(log, out)
    print(f"{summary_line(metrics, run_info)} -> {out}")
    if metrics["crashed"]:
        print(
            f"mcopter-offboard simulate: the vehicle crashed at t = {crash_time_s(log):.3f} s "
            f"(metrics and figures written to {out})",
            file=sys.stderr,
        )
        return EXIT_FLIGHT_FAILED
    return 0


def crash_time_s(log: FlightLog) -> float:
    """When a crashed flight hit the ground [s]: the first controller instant after the
    last one airborne (a crash leaves the vehicle at rest at z = 0 for good)."""
    import numpy as np

    t = np.asarray(log.t_s)
    airborne = np.flatnonzero(np.asarray(log.true_p_enu)[:, 2] > 0.0)
    if airborne.size == 0:
        return float(t[0])
    return float(t[min(int(airborne[-1]) + 1, t.shape[0] - 1)])
