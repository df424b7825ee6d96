"""``mcopter-offboard demo`` (``make demo``): the paper's scenario flown over loopback MAVLink.

For each output mode (default ``attitude``, what PX4 and ArduPilot take today, and
``rotors``, the paper's rotor-speed control): bind ``udpin:127.0.0.1:0`` (a free port),
start ``mcopter-sim`` as a subprocess in lockstep sending to it, fly
``configs/missions/paper_square.yaml`` with the real offboard process (take-off, the
square, landing, disarm), stop the simulator, then write into ``out/demo/<output>/`` the
flight log (``mavlink.tlog``, ``flight.npz``, ``meta.json``), the simulate command's
figures and ``metrics.json``; ``out/demo/summary.json`` and a summary table at the end.

The simulator runs ``configs/scenarios/paper_square.yaml`` turned into a flight from the
ground: the vehicle starts at rest below the first waypoint and every timed term of the
scenario (the sinusoids' phases, the 0.5 m/s^2 step at 6 s, the +30 % mass and inertia at
10 s) is shifted by ``--start`` seconds, the vehicle-clock time at which the offboard
process starts the trajectory (it hovers at the first waypoint until then). In trajectory
time the disturbances are therefore exactly the in-process scenario's, and the metrics mean
the same as ``mcopter-offboard simulate``'s.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..cli import nonempty_path
from .fly import OUTPUTS

if TYPE_CHECKING:
    from tqdm import tqdm

    from ..config.mission import MissionConfig

ROOT = Path(__file__).resolve().parents[2]
VEHICLE = ROOT / "configs/paper_quad.yaml"
SCENARIO = ROOT / "configs/scenarios/paper_square.yaml"
MISSION = ROOT / "configs/missions/paper_square.yaml"
#: targets of issue 5 for motor_sta on paper_square (metric -> upper bound)
TARGETS = {
    "rmse_position_m": 0.005,
    "max_error_after_perturbation_m": 0.015,
    "recovery_time_s": 0.5,
    "saturation_fraction": 0.01,
}
#: State-age limit of the demo's flights [s]: in lockstep the vehicle waits for the
#: controller, so a desktop that deschedules it for 0.1-0.3 s is not a stale vehicle
#: (mcopter-sim's lockstep timeout, 0.5 s, is longer still).
LOCKSTEP_STATE_AGE_S = 0.3
#: Link-latency limit of the demo's flights [s], for the same reason: in lockstep a late
#: setpoint costs no tracking (the vehicle waits for it), while on a loaded desktop the two
#: processes queue for the CPU (TIMESYNC round trips of 30-60 ms were measured over a 5 ms
#: link at load 7.5 on 2 cores) and the mission's 30 ms monitor would land a good flight.
LOCKSTEP_LINK_LATENCY_S = 0.25
#: Latest --start [s]: an hour of hovering is about a multicopter's endurance.
MAX_START_S = 3600.0
#: A trajectory start later than requested by more than this shifts the disturbances [s].
LATE_START_TOLERANCE_S = 0.05


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the main job: fly the paper scenario over loopback MAVLink")
    p.add_argument(
        "--out", type=nonempty_path, default=Path("out"), help="output root (default out)"
    )
    p.add_argument(
        "--outputs", default="attitude,rotors", help="comma-separated output modes to fly"
    )
    p.add_argument("--controller", default="motor_sta", help="control law (default motor_sta)")
    p.add_argument("--personality", choices=("px4", "ardupilot"), default="px4")
    p.add_argument(
        "--start", type=_seconds, default=12.0, metavar="S",
        help="vehicle time at which the trajectory starts (default 12 s; set-up and "
        f"take-off need about 6 s; at most {MAX_START_S:g} s)",
    )  # fmt: skip
    p.set_defaults(run=run)


def _seconds(text: str) -> float:
    """argparse type: a finite time 0 .. :data:`MAX_START_S` [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a time in seconds") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite time >= 0 s")
    if value > MAX_START_S:
        raise argparse.ArgumentTypeError(
            f"{text!r}: at most {MAX_START_S:g} s (an hour of hovering before the trajectory "
            "is about a multicopter's endurance)"
        )
    return value


def lockstep_mission(mission: MissionConfig) -> MissionConfig:
    """``mission`` with its state-age and link-latency limits raised to
    :data:`LOCKSTEP_STATE_AGE_S` and :data:`LOCKSTEP_LINK_LATENCY_S`."""
    age = max(mission.safety.max_state_age_s, LOCKSTEP_STATE_AGE_S)
    latency = max(mission.safety.max_link_latency_s, LOCKSTEP_LINK_LATENCY_S)
    update = {"max_state_age_s": age, "max_link_latency_s": latency}
    safety = mission.safety.model_copy(update=update)
    return mission.model_copy(update={"safety": safety})


def run(args: argparse.Namespace) -> int:
    from ..config import ConfigError, load_scenario, load_vehicle_file
    from ..config.mission import load_mission
    from ..control.registry import unknown_controller

    controller_name = args.controller
    if (unknown := unknown_controller(controller_name)) is not None:
        print(f"mcopter-offboard demo: error: --controller: {unknown}", file=sys.stderr)
        return 2
    outputs = [o.strip() for o in args.outputs.split(",") if o.strip()]
    bad = [o for o in outputs if o not in OUTPUTS]
    if bad or not outputs:
        print(f"mcopter-offboard demo: error: --outputs: unknown {bad or outputs}", file=sys.stderr)
        return 2
    try:
        vehicle_file = load_vehicle_file(VEHICLE)
        scenario = load_scenario(SCENARIO)
        mission = lockstep_mission(load_mission(MISSION))
    except ConfigError as exc:
        print(f"mcopter-offboard demo: error: {exc}", file=sys.stderr)
        return 2
    root = Path(args.out) / "demo"
    root.mkdir(parents=True, exist_ok=True)
    scenario_file = write_mavlink_scenario(scenario, args.start, root / "scenario_mavlink.yaml")
    rows, code = [], 0
    for output in outputs:
        row = fly_once(
            output, controller_name, vehicle_file, mission, scenario_file, args, root / output
        )
        rows.append(row)
        code = code or row["exit_code"]
    (root / "summary.json").write_text(json.dumps(rows, indent=2) + "\n")
    print(summary_table(rows, controller_name, args.personality))
    print(f"figures, metrics and logs: {root}/<output>/")
    return code


def write_mavlink_scenario(scenario: object, start_s: float, path: Path) -> Path:
    """``scenario`` started from rest on the ground with every timed term shifted by
    ``start_s`` [s]; written as YAML to ``path`` (validated by the scenario schema)."""
    import yaml
    from pydantic import ValidationError

    from ..config import ScenarioConfig
    from ..config.errors import from_validation_error

    d = scenario.model_dump(mode="json")
    x, y, _ = d["initial"]["position_m"]
    d["initial"].update(position_m=[x, y, 0.0], velocity_m_s=[0.0, 0.0, 0.0], on_ground=True)
    accel = d["disturbances"]["acceleration_enu"]
    for term in accel["sinusoids"]:  # the same sinusoid, its phase kept within one turn
        shifted = term["phase_rad"] - 2.0 * math.pi * term["frequency_hz"] * start_s
        term["phase_rad"] = math.remainder(shifted, 2.0 * math.pi)
    for step in accel["steps"]:
        step["t_s"] += start_s
    for event in d["events"]:
        event["t_s"] += start_s
    d["duration_s"] += start_s
    d["name"] = f"{d['name']}_mavlink"
    d["description"] = (
        f"{scenario.name} from the ground, every timed term shifted by {start_s:g} s "
        "(written by mcopter-offboard demo)"
    )
    try:
        ScenarioConfig.model_validate(d)
    except ValidationError as exc:  # e.g. a shift past the scenario's bounds
        raise from_validation_error(f"{path} (shifted by --start {start_s:g} s)", exc) from None
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def start_simulator(
    port: int, scenario_file: Path, personality: str, log: Path, extra: Sequence[str] = ()
) -> object:
    """``mcopter-sim`` in lockstep sending to ``udpout:127.0.0.1:port`` (``extra``: more of
    its options, e.g. ``--seed``)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable, "-m", "mcopter_sim.cli", "--mavlink", f"udpout:127.0.0.1:{port}",
        "--config", str(VEHICLE), "--scenario", str(scenario_file), "--lockstep",
        "--personality", personality, *extra,
    ]  # fmt: skip
    with open(log, "w") as sink:
        return subprocess.Popen(cmd, stdout=sink, stderr=subprocess.STDOUT, cwd=ROOT)


def stop_simulator(proc: subprocess.Popen) -> None:
    """SIGTERM (a clean stop), then SIGKILL after 5 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def fly_once(
    output: str,
    controller_name: str,
    vehicle_file: object,
    mission: object,
    scenario_file: Path,
    args: argparse.Namespace,
    log_dir: Path,
    *,
    figures: bool = True,
    sim_args: Sequence[str] = (),
) -> dict:
    """One flight; returns its summary row (with ``metrics``; figures drawn if asked);
    ``sim_args`` are passed on to ``mcopter-sim``."""
    from tqdm import tqdm

    from ..config import load_scenario
    from ..control.registry import make_controller
    from ..offboard.errors import OffboardError
    from ..offboard.mission.flight import FlyOptions
    from ..offboard.mission.session import fly_on_link, open_link
    from .plot import harness_log, write_report

    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=log_dir)
    sim = start_simulator(
        link.local_address[1], scenario_file, args.personality, log_dir / "sim.log", sim_args
    )
    bar = tqdm(total=100, desc=f"{output:>13}", unit="%", file=sys.stderr, leave=True)
    options = FlyOptions(
        output=output,
        rate_hz=vehicle_file.controller.rate_hz,
        arm=True,
        log_dir=log_dir,
        progress=_progress(bar),
        echo=lambda text: bar.write(f"mcopter-offboard: {text}", file=sys.stderr),
        trajectory_start_vehicle_s=args.start,
        meta_extra={"scenario_file": str(scenario_file), "scenario": "paper_square (MAVLink)"},
    )
    t0 = time.monotonic()
    try:
        controller = make_controller(controller_name, vehicle_file)
        result = fly_on_link(link, vehicle_file, mission, controller, options)
    except OffboardError as exc:
        return {"output": output, "exit_code": exc.exit_code, "message": str(exc)}
    finally:
        wall = time.monotonic() - t0
        bar.close()
        stop_simulator(sim)
    row = {"output": output, "exit_code": result.exit_code, "outcome": result.outcome}
    row.update(message=result.message, timing=result.meta["timing"], wall_s=wall)
    t_v = result.columns.get("t_vehicle_s")
    row["sim_s"] = float(t_v[-1] - t_v[0]) if t_v is not None and t_v.size else math.nan
    late = _late_start(result.columns, args.start)
    if late is not None and row["exit_code"] == 0:
        row.update(exit_code=2, message=late)
    with contextlib.suppress(ValueError):
        log = harness_log(result.columns, result.meta, load_scenario(scenario_file))
        if figures:
            row["metrics"] = write_report(log, result.columns, log_dir)
        else:
            from ..metrics import compute_metrics

            row["metrics"] = compute_metrics(log).to_json_dict()
    return row


def _late_start(columns: dict, start_s: float) -> str | None:
    """Why the metrics are not the scenario's if the trajectory began after ``start_s``."""
    from ..offboard.phase import Phase

    t_v, phase = columns.get("t_vehicle_s"), columns.get("phase")
    if t_v is None or phase is None or not (phase == Phase.TRAJECTORY).any():
        return None
    t0 = float(t_v[phase == Phase.TRAJECTORY][0])
    if t0 <= start_s + LATE_START_TOLERANCE_S:
        return None
    return (
        f"the trajectory began at vehicle time {t0:.2f} s, after --start {start_s:g} s: the "
        f"disturbances were not where the scenario puts them; use --start {math.ceil(t0)} "
        "or later"
    )


def _progress(bar: tqdm) -> Callable[[float, str], None]:
    def update(fraction: float, phase: str) -> None:
        n = round(100 * fraction)
        if n != bar.n:
            bar.n = n
            bar.set_postfix_str(phase.lower(), refresh=True)

    return update


def summary_table(rows: list[dict], controller: str, personality: str) -> str:
    """The demo's table: tracking metrics against the targets, and the loop's timing."""
    head = (
        f"{'output':<14}{'rmse':>9}{'max>10s':>10}{'recov':>8}{'sat':>7}{'max w':>8}"
        f"{'cycles':>8}{'p50':>7}{'p99':>7}{'missed':>7}{'speed':>7}  outcome"
    )
    units = (
        f"{'':<14}{'[mm]':>9}{'[mm]':>10}{'[s]':>8}{'[%]':>7}{'[r/s]':>8}"
        f"{'':>8}{'[ms]':>7}{'[ms]':>7}{'':>7}{'[x]':>7}"
    )
    lines = [
        f"paper_square over loopback MAVLink: mcopter-sim ({personality}, lockstep), "
        f"controller {controller}",
        head,
        units,
    ]
    for r in rows:
        m, t = r.get("metrics") or {}, r.get("timing") or {}
        speed = r.get("sim_s", math.nan) / r["wall_s"] if r.get("wall_s") else math.nan
        lines.append(
            f"{r['output']:<14}{_f(m.get('rmse_position_m'), 1e3, 2):>9}"
            f"{_f(m.get('max_error_after_perturbation_m'), 1e3, 2):>10}"
            f"{_f(m.get('recovery_time_s'), 1, 2):>8}{_f(m.get('saturation_fraction'), 100, 1):>7}"
            f"{_f(m.get('max_rotor_speed_rad_s'), 1, 0):>8}{t.get('state_cycles', 0):>8}"
            f"{_f(t.get('latency_ms_p50'), 1, 2):>7}{_f(t.get('latency_ms_p99'), 1, 2):>7}"
            f"{t.get('missed_deadlines', 0):>7}{_f(speed, 1, 1):>7}  {r.get('outcome', 'error')}"
            + ("" if r["exit_code"] == 0 else f": {r.get('message', '')}")
        )
    lines.append(
        f"{'target':<14}{_f(TARGETS['rmse_position_m'], 1e3, 1, '<='):>9}"
        f"{_f(TARGETS['max_error_after_perturbation_m'], 1e3, 1, '<='):>10}"
        f"{_f(TARGETS['recovery_time_s'], 1, 1, '<='):>8}"
        f"{_f(TARGETS['saturation_fraction'], 100, 1, '<='):>7}"
    )
    return "\n".join(lines)


def _f(value: float | None, scale: float, digits: int, prefix: str = "") -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    return f"{prefix}{value * scale:.{digits}f}"
