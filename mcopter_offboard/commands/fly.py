"""``mcopter-offboard fly``: fly a mission on a real (or simulated) vehicle over MAVLink.

Exit codes are listed in :mod:`mcopter_offboard.offboard.errors` and docs/offboard.md.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..cli import nonempty_path

#: the setpoint forms (mcopter_offboard.offboard.output.outputs); kept here so that building the
#: parser imports nothing heavy
OUTPUTS = ("attitude", "rates", "thrust_torque", "rotors")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fly",
        help="fly a mission over MAVLink (PX4 OFFBOARD / ArduPilot GUIDED_NOGPS)",
        description="Connect to a vehicle, run the control law on its telemetry and stream "
        "setpoints: take-off, the mission's trajectory, landing, disarm. Arms only with "
        "--arm (or a confirmation typed on a terminal). Ctrl-C lands; Ctrl-C twice stops "
        "streaming at once (the autopilot's failsafe takes over).",
    )
    p.add_argument(
        "--connect",
        required=True,
        metavar="CONN",
        help="pymavlink connection string: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
        "/dev/ttyUSB0,921600 (PX4 SITL's offboard port: udpin:127.0.0.1:14540)",
    )
    p.add_argument(
        "--config", required=True, metavar="VEHICLE.yaml", type=nonempty_path, help="vehicle YAML"
    )
    p.add_argument(
        "--mission", required=True, metavar="MISSION.yaml", type=nonempty_path, help="mission YAML"
    )
    p.add_argument("--output", choices=OUTPUTS, default="attitude", help="setpoint form")
    p.add_argument("--rate", type=float, metavar="HZ", help="control rate (default: config)")
    p.add_argument("--arm", action="store_true", help="allow arming without asking")
    p.add_argument(
        "--log", metavar="DIR", type=nonempty_path, help="write mavlink.tlog + flight.npz"
    )
    p.add_argument("--controller", default="motor_sta", metavar="NAME", help="control law")
    p.add_argument(
        "--target-system", type=int, metavar="ID", help="fly only this system id (1 .. 255)"
    )
    p.add_argument(
        "--failsafe-land",
        action="store_true",
        help="set the autopilot's failsafe that lands if this process dies or stops "
        "streaming (PX4 COM_OBL_RC_ACT = 4, ArduPilot FS_GCS_ENABLE = 5), given back at the "
        "end; without it the autopilot's own settings decide (docs/firmware.md)",
    )
    p.add_argument(
        "--px4-events",
        metavar="JSON",
        type=nonempty_path,
        help="PX4 event metadata (all_events.json) to tell PX4's EVENT messages, its refusal "
        "reasons, in words (default: $MCOPTER_PX4_EVENTS; without it: event id and arguments)",
    )
    key = p.add_mutually_exclusive_group()
    key.add_argument(
        "--signing-key-file", metavar="PATH", help="MAVLink 2 signing key: 64 hex digits, "
        "32 raw bytes or a passphrase (SHA-256), read from this file",
    )  # fmt: skip
    key.add_argument(
        "--signing-key-env", metavar="VAR", help="... or from this environment variable"
    )
    p.set_defaults(run=run)


def _confirm_on_tty(question: str) -> bool:
    """Ask on the terminal; anything but y/yes is a no."""
    try:
        answer = input(f"{question} [y/N] ")
    except EOFError:
        return False
    return answer.strip().lower() in ("y", "yes")


def run(args: argparse.Namespace) -> int:
    from ..config import load_vehicle_file
    from ..config.mission import load_mission
    from ..offboard import errors
    from ..offboard.link.mav import load_signing_key, parse_connection
    from ..offboard.mission.flight import FlyOptions
    from ..offboard.mission.session import fly

    try:
        parse_connection(args.connect)
        if args.target_system is not None and not 1 <= args.target_system <= 255:
            raise errors.OffboardError(
                f"--target-system {args.target_system}: must be a MAVLink system id, 1 .. 255"
            )
        vehicle_file = load_vehicle_file(args.config)
        mission = load_mission(args.mission)
        rate = float(args.rate) if args.rate is not None else vehicle_file.controller.rate_hz
        if not 1.0 <= rate <= 1000.0:
            raise errors.OffboardError(f"--rate {rate:g}: must be within 1 .. 1000 Hz")
        controller = _controller(args.controller, vehicle_file, rate)
        key = load_signing_key(key_file=args.signing_key_file, key_env=args.signing_key_env)
        events = _event_catalog(args.px4_events)
        if args.log is not None:
            _make_log_dir(args.log)
        options = FlyOptions(
            output=args.output,
            rate_hz=rate,
            arm=bool(args.arm),
            confirm=_confirm_on_tty if sys.stdin.isatty() else None,
            log_dir=args.log,
            target_system=args.target_system,
            events=events,
            failsafe_land=bool(args.failsafe_land),
        )
        result = fly(args.connect, vehicle_file, mission, controller, options, signing_key=key)
    except errors.OffboardError as exc:
        print(f"mcopter-offboard: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("mcopter-offboard: interrupted before the flight started", file=sys.stderr)
        return errors.EXIT_SIGINT
    _report(result, args.log)
    return result.exit_code


def _make_log_dir(path: Path) -> None:
    """Create ``--log DIR`` (and its parents) before connecting; one clear error if we
    cannot, rather than an OSError once the link is being opened."""
    from ..offboard.errors import OffboardError

    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OffboardError(
            f"--log {path}: cannot create (exists and is not a directory)"
        ) from None
    except OSError as exc:
        raise OffboardError(f"--log {path}: cannot create ({exc.strerror or exc})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OffboardError(f"--log {path}: cannot write into it (permission denied)")


def _event_catalog(path: Path | None) -> object:
    """PX4's event metadata from ``--px4-events`` or $MCOPTER_PX4_EVENTS (empty: neither)."""
    from ..offboard.errors import OffboardError
    from ..offboard.vehicle.events import EventCatalog, default_catalog_path

    path = path or default_catalog_path()
    if path is None:
        return EventCatalog.empty()
    try:
        return EventCatalog.load(path)
    except ValueError as exc:
        raise OffboardError(f"--px4-events: {exc}") from None


def _controller(name: str, vehicle_file: object, rate_hz: float) -> object:
    from ..control.registry import make_controller
    from ..offboard.errors import OffboardError

    try:
        return make_controller(name, vehicle_file, rate_hz)
    except KeyError as exc:
        raise OffboardError(str(exc.args[0]) if exc.args else str(exc)) from None


def _report(result: object, log_dir: Path | None) -> None:
    t = result.meta.get("timing", {})
    line = (
        f"{result.outcome} (exit {result.exit_code}): {t.get('state_cycles', 0)} cycles, "
        f"latency p50 {t.get('latency_ms_p50', float('nan')):.2f} ms, "
        f"p99 {t.get('latency_ms_p99', float('nan')):.2f} ms, "
        f"missed deadlines {t.get('missed_deadlines', 0)}"
    )
    print(line)
    if result.message:
        stream = sys.stderr if result.exit_code else sys.stdout
        print(f"mcopter-offboard: {result.message}", file=stream)
    if log_dir is not None:
        print(f"log: {log_dir}/mavlink.tlog, {log_dir}/flight.npz")
