"""``mcopter-offboard plot LOG_DIR``: the simulate command's figures and metrics from a
flight log of ``fly`` (``flight.npz`` + ``meta.json``).

The flight log is turned into the simulate command's :class:`~mcopter_offboard.harness.
FlightLog` over the trajectory window (trajectory time 0 .. ``trajectory_duration_s``, cycles
run on fresh state), so Figs. 3-7 and ``metrics.json`` mean the same as in-process:

- time ``t_s`` = time since the trajectory started (vehicle clock);
- "true" state = what the vehicle reported (over MAVLink nothing else is known), rotor
  speeds = the law's command;
- disturbance and parameter-change columns: from the scenario the simulator ran, if the log
  names one (``meta.json`` ``scenario_file``, whose clock is the vehicle clock) or
  ``--scenario`` gives it; zero otherwise.

Also ``fig8_loop_timing.png``: state-received -> setpoint-sent latency and state age.

A log whose flight did not finish writing ``flight.npz`` (killed, disk full) is read from
its ``flight.chunks`` up to the last complete chunk: the figures of what is there, and a
line saying so. An empty, truncated or corrupt log, or an ``--out`` that is not a
directory: one line, exit 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

TIMING_FIGURE = "fig8_loop_timing.png"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="figures and metrics of a fly/demo flight log")
    p.add_argument("log_dir", metavar="LOG_DIR", type=Path, help="directory with flight.npz")
    p.add_argument("--out", type=Path, help="where to write (default: LOG_DIR)")
    p.add_argument("--scenario", type=Path, help="scenario YAML on the vehicle clock")
    p.set_defaults(run=run)


#: what the figures read from a flight log
REQUIRED = (
    "t_mono_s", "t_vehicle_s", "t_traj_s", "trigger", "state_age_s", "p_enu", "v_enu",
    "q_enu_flu", "w_flu",
)  # fmt: skip


def _error(where: object, text: object) -> int:
    print(f"mcopter-offboard plot: error: {where}: {text}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from ..offboard.log.flightlog import load_log

    out = args.out or args.log_dir
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        return _error(f"--out {args.out}", "exists and is not a directory")
    try:
        columns, meta = load_log(args.log_dir)
        check_columns(columns)
        log = harness_log(columns, meta, _scenario(args.scenario or meta.get("scenario_file")))
    except (OSError, ValueError) as exc:  # ConfigError is a ValueError: it names its file
        return _error(args.log_dir, _one_line(exc))
    partial = meta.get("log_partial")
    if partial:
        print(f"mcopter-offboard plot: {args.log_dir}: {_partial_line(partial, columns)}")
    try:
        metrics = write_report(log, columns, out)
    except OSError as exc:
        return _error(out, f"cannot write the figures ({exc.strerror or exc})")
    print(f"{_line(metrics)} -> {out}")
    return 0


def _one_line(exc: BaseException) -> str:
    text = getattr(exc, "strerror", None) if isinstance(exc, OSError) else None
    text = text or str(exc) or type(exc).__name__
    return " ".join(text.split())


def _partial_line(partial: dict, columns: dict[str, np.ndarray]) -> str:
    """What a log read from its chunks holds, in words."""
    t = columns["t_mono_s"]
    span = float(t[-1] - t[0]) if t.size else 0.0
    tail = partial.get("dropped_bytes", 0)
    return (
        f"partial log: the flight did not finish writing flight.npz; figures of the "
        f"{partial.get('rows', 0)} cycles ({span:.1f} s) in {partial.get('chunks', 0)} complete "
        f"chunks of {partial.get('source', 'flight.chunks')}"
        + (f" ({tail} bytes of an incomplete chunk after them dropped)" if tail else "")
    )


def check_columns(columns: dict[str, np.ndarray]) -> None:
    """A flight log's columns: the ones the figures need, all of one length (ValueError)."""
    if not columns:
        raise ValueError("the log holds no cycle (the flight ended during set-up)")
    missing = [name for name in REQUIRED if name not in columns]
    if missing:
        raise ValueError(f"not a flight log of fly (no column {', '.join(missing)})")
    lengths = {name: np.shape(col)[0] if np.ndim(col) else -1 for name, col in columns.items()}
    if len(set(lengths.values())) != 1:
        odd = min(lengths, key=lambda k: lengths[k])
        raise ValueError(
            f"corrupt flight log: column {odd} has {lengths[odd]} rows, "
            f"t_mono_s {lengths['t_mono_s']}"
        )
    for name, col in columns.items():
        if not np.issubdtype(np.asarray(col).dtype, np.number):
            raise ValueError(f"corrupt flight log: column {name} is not numeric")


def _scenario(path: object) -> object | None:
    if not path:
        return None
    from ..config import load_scenario

    return load_scenario(Path(str(path)))


def _line(m: dict) -> str:
    def mm(key: str) -> str:
        v = m.get(key)
        return "n/a" if v is None else f"{1000.0 * v:.2f} mm"

    return f"rmse {mm('rmse_position_m')}, max after 10 s {mm('max_error_after_perturbation_m')}"


def write_report(log: object, columns: dict[str, np.ndarray], out: Path) -> dict:
    """Figures 3-7 (+ loop timing) and ``metrics.json`` into ``out``; returns the metrics."""
    from ..figures import write_figures
    from ..metrics import compute_metrics, json_safe

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_figures(log, out)
    timing_figure(columns).savefig(out / TIMING_FIGURE, dpi=110)
    metrics = compute_metrics(log).to_json_dict()
    doc = json_safe({**metrics, "run": log.meta()})
    (out / "metrics.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    return metrics


def _window(columns: dict[str, np.ndarray], meta: dict) -> np.ndarray:
    duration = float(meta.get("trajectory_duration_s") or math.inf)
    t = columns["t_traj_s"]
    ok = (columns["trigger"] == 0) & np.isfinite(t) & (t >= -1e-9) & (t <= duration + 1e-9)
    if "ref_p_enu" in columns:
        ok &= np.all(np.isfinite(columns["ref_p_enu"]), axis=1)
    return ok


def harness_log(columns: dict[str, np.ndarray], meta: dict, scenario: object | None) -> object:
    """The trajectory window of a flight log as a harness ``FlightLog``: the reference,
    setpoint and diagnostics columns by their shared names (:mod:`..logschema`); the state
    the vehicle reported as both truth and measurement (over MAVLink nothing else is known)."""
    from ..harness import FlightLog
    from ..logschema import DIAG_PREFIX, REFERENCE_COLUMNS, SETPOINT_COLUMNS

    if "t_traj_s" not in columns or "cmd_thrust_n" not in columns:
        raise ValueError("no controlled flight in this log (it ended before take-off)")
    ok = _window(columns, meta)
    if not ok.any():
        raise ValueError("the log holds no cycle of the trajectory")

    def col(name: str) -> np.ndarray:
        return np.asarray(columns[name][ok], dtype=float)

    n = int(ok.sum())
    dist, wind, mass = _scenario_columns(scenario, col("t_vehicle_s"))
    ages = col("state_age_s")
    shared = {name: col(name) for name in SETPOINT_COLUMNS}
    for name, (shape, _, _) in REFERENCE_COLUMNS.items():  # older logs: no jerk, heading rate
        shared[name] = col(name) if name in columns else np.zeros((n, 3) if "3" in shape else n)
    shared["saturated"] = shared["saturated"] > 0.5
    state = {name: col(name) for name in ("p_enu", "v_enu", "q_enu_flu", "w_flu")}
    return FlightLog(
        controller=str(meta.get("controller", "?")),
        scenario=str(meta.get("scenario") or meta.get("mission", "?")),
        vehicle=str(meta.get("vehicle", "?")),
        seed=int(meta.get("seed", 0)),
        controller_rate_hz=float(meta.get("rate_hz", math.nan)),
        physics_rate_hz=math.nan,
        crashed=False,
        landed=meta.get("outcome") == "landed",
        t_s=col("t_traj_s"),
        **{f"true_{name}": v for name, v in state.items()},
        **{f"meas_{name}": v for name, v in state.items()},
        true_omega_rad_s=shared["cmd_rotor_speeds_rad_s"],
        meas_age_position_s=ages,
        meas_age_attitude_s=ages,
        **shared,
        active=np.ones(n, dtype=bool),
        dist_accel_enu_m_s2=dist,
        wind_enu_m_s=wind,
        mass_scale=mass,
        diagnostics={k[len(DIAG_PREFIX) :]: col(k) for k in columns if k.startswith(DIAG_PREFIX)},
    )


def _scenario_columns(
    scenario: object | None, t_vehicle_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Aerodynamic acceleration, wind, mass scale of the scenario at the vehicle times."""
    n = t_vehicle_s.shape[0]
    if scenario is None:
        return np.zeros((n, 3)), np.zeros((n, 3)), np.ones(n)
    profile = scenario.disturbances.acceleration_enu
    dist = np.array([profile.at(float(t)) for t in t_vehicle_s]).reshape(n, 3)
    wind = np.tile(np.asarray(scenario.disturbances.wind_enu_m_s, dtype=float), (n, 1))
    mass = np.ones(n)
    for event in scenario.events:
        mass[t_vehicle_s >= event.t_s - 1e-9] = event.mass_scale
    return dist, wind, mass


def timing_figure(columns: dict[str, np.ndarray]) -> object:
    """Latency (state received -> setpoint sent) histogram and state age over time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    lat = columns.get("latency_s", np.zeros(0)) * 1e3
    lat = lat[np.isfinite(lat)]
    if lat.size:
        ax1.hist(lat, bins=60, color="tab:blue")
        for q, ls in ((50, "--"), (99, ":")):
            ax1.axvline(np.percentile(lat, q), color="k", ls=ls, label=f"p{q}")
        ax1.legend()
    ax1.set_xlabel("state received -> setpoint sent [ms]")
    ax1.set_ylabel("cycles")
    t = columns["t_mono_s"] - columns["t_mono_s"][0]
    ax2.plot(t, columns["state_age_s"] * 1e3, lw=0.7)
    ax2.set_xlabel("wall time [s]")
    ax2.set_ylabel("state age [ms]")
    fig.suptitle("offboard loop timing")
    fig.tight_layout()
    return fig
