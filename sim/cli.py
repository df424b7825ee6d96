"""``mcopter-sim``: the quadrotor simulator as a MAVLink vehicle.

    mcopter-sim --mavlink udpout:127.0.0.1:14540 --config configs/paper_quad.yaml \\
        [--scenario FILE] [--personality px4|ardupilot] [--lockstep] [--speed X]

Runs until Ctrl-C / SIGTERM (or ``--duration`` simulated seconds). Configuration errors
print one line and exit 2.
"""

from __future__ import annotations

import argparse
import gc
import signal
import sys
from pathlib import Path

DEFAULT_CONNECTION = "udpout:127.0.0.1:14540"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mcopter-sim",
        description="Quadrotor simulator with the paper's parameters that speaks MAVLink 2 "
        "like PX4 (or ArduPilot). See docs/mavlink_sim.md.",
    )
    p.add_argument(
        "--mavlink",
        metavar="CONN",
        default=DEFAULT_CONNECTION,
        help="pymavlink connection string (default %(default)s: send to a client that "
        "listens with udpin:127.0.0.1:14540); nothing else is bound or sent to",
    )
    p.add_argument(
        "--config", metavar="FILE", default="configs/paper_quad.yaml", help="vehicle YAML"
    )
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (disturbances, sensors...)")
    p.add_argument("--personality", choices=("px4", "ardupilot"), default="px4")
    p.add_argument(
        "--lockstep",
        action="store_true",
        help="simulated time advances one control period per setpoint received",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="X",
        help="real-time factor of the wall-clock pacing (default 1)",
    )
    p.add_argument(
        "--spin",
        action="store_true",
        help="busy-wait the real-time pacing instead of sleeping in select (a CPU of its "
        "own: waits of a VM's scheduler can overshoot by several ms)",
    )
    p.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="lockstep control rate (default: the scenario's controller_rate_hz, else the "
        "vehicle file's controller.rate_hz); also parameter SIM_CTRL_HZ",
    )
    p.add_argument(
        "--lockstep-timeout",
        type=float,
        metavar="S",
        help="wall seconds without a setpoint after which lockstep runs in real time "
        "(default 0.5: mcopter_sim.mavlink.server.LOCKSTEP_TIMEOUT_S)",
    )
    p.add_argument("--physics-rate", type=float, metavar="HZ", help="RK4 rate (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="seed of turbulence and sensor noise")
    p.add_argument(
        "--duration", type=float, metavar="S", help="stop after this much simulated time"
    )
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a vehicle parameter at boot, e.g. --param GUID_OPTIONS=8 (repeatable)",
    )
    p.add_argument("--quiet", action="store_true", help="no start-up / exit summary")
    return p


def _error(msg: str) -> int:
    print(f"mcopter-sim: error: {msg}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from mcopter_offboard.config import ConfigError, load_scenario, load_vehicle_file

    try:
        vehicle_file = load_vehicle_file(Path(args.config))
        scenario = load_scenario(Path(args.scenario)) if args.scenario else None
    except ConfigError as exc:
        return _error(str(exc))
    if not args.speed > 0:
        return _error(f"--speed must be > 0 (got {args.speed})")
    rate = args.rate
    if rate is None:
        rate = scenario.controller_rate_hz if scenario is not None else None
    if rate is None:
        rate = vehicle_file.controller.rate_hz
    from .mavlink import SimServer, VehicleCore

    params: dict[str, float] = {}
    for item in args.param:
        name, sep, value = item.partition("=")
        try:
            params[name.strip()] = float(value) if sep else float("nan")
        except ValueError:
            return _error(f"--param {item!r}: expected NAME=NUMBER")
    try:
        core = VehicleCore(
            vehicle_file.vehicle,
            scenario,
            personality=args.personality,
            seed=args.seed,
            physics_rate_hz=args.physics_rate,
            control_rate_hz=rate,
            params=params,
        )
        timeout = (
            {} if args.lockstep_timeout is None else {"lockstep_timeout_s": args.lockstep_timeout}
        )
        server = SimServer(
            core, args.mavlink, lockstep=args.lockstep, speed=args.speed, spin=args.spin, **timeout
        )
        server.open()
    except (ValueError, OSError) as exc:
        return _error(str(exc))

    def _terminate(_signum: int, _frame: object) -> None:  # SIGTERM -> clean stop, like Ctrl-C
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _terminate)
    if not args.quiet:
        mode = f"lockstep at {rate:g} Hz" if args.lockstep else f"real time x{args.speed:g}"
        print(
            f"mcopter-sim: {args.personality} vehicle {vehicle_file.vehicle.name} on "
            f"{args.mavlink}, {mode}",
            file=sys.stderr,
            flush=True,
        )
    # Real-time pacing: the set-up objects (configs, pymavlink's dialect, numpy, ~60k of
    # them) would make every full (generation 2) collection a 25-50 ms stall of the
    # loop, i.e. skipped or late state samples; frozen, a collection scans only what the
    # loop allocates since (well under 1 ms).
    gc.collect()
    gc.freeze()
    try:
        server.run(duration_s=args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    if not args.quiet:
        c = core.counters
        print(
            f"mcopter-sim: stopped at t = {core.t_s:.3f} s; frames {c.frames}, bad "
            f"{c.bad_frames}, unknown {c.unknown}, wrong target {c.wrong_target}, "
            f"setpoints {c.setpoints}, sent {c.sent}",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
