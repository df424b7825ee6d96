"""``mcopter-sim``: the quadrotor simulator as a MAVLink vehicle.

    mcopter-sim --mavlink udpout:127.0.0.1:14540 [--config configs/paper_quad.yaml] \\
        [--scenario FILE] [--personality px4|ardupilot] [--lockstep] [--speed X] \\
        [--allow-sysid N[,N...]] [--signing-key-file FILE | --signing-key-env VAR]

Runs until Ctrl-C / SIGTERM (or ``--duration`` simulated seconds). Configuration errors
print one line and exit 2. Without ``--config`` the paper's vehicle is found beside the
installed package (``configs/paper_quad.yaml`` of the source tree), whatever the current
directory.
"""

from __future__ import annotations

import argparse
import gc
import importlib.resources
import math
import re
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from mcopter_offboard.connection import check_connection

if TYPE_CHECKING:
    from mcopter_offboard.config import ScenarioConfig, VehicleFile

DEFAULT_CONNECTION = "udpout:127.0.0.1:14540"
#: Largest --speed: the loop steps as fast as it can when behind, ~20x on one core.
MAX_SPEED = 1000.0
#: --physics-rate range [Hz] (a 1e9 Hz RK4 is a hang, not a simulation).
PHYSICS_RATE_HZ = (100.0, 20000.0)
#: The vehicle file flown without --config (relative to the repository / package data).
DEFAULT_VEHICLE = "configs/paper_quad.yaml"


def default_vehicle() -> Path | str:
    """The default vehicle file, found from the package (not the current directory), or
    the one-line reason it is missing: package data ``mcopter_sim/configs/`` if a build
    ships it, else ``configs/`` of the source tree the package lives in (editable and
    in-tree installs)."""
    candidates: list[Path] = []
    try:
        data = importlib.resources.files("mcopter_sim").joinpath(DEFAULT_VEHICLE)
        if isinstance(data, Path):
            candidates.append(data)
    except (ModuleNotFoundError, TypeError):
        pass
    candidates.append(Path(__file__).resolve().parent.parent / DEFAULT_VEHICLE)
    for path in candidates:
        if path.is_file():
            return path
    return (
        f"no default vehicle file ({DEFAULT_VEHICLE} not found beside the package: "
        f"{candidates[-1]}); give one with --config FILE"
    )


def parse_sysids(text: str) -> frozenset[int] | str:
    """``--allow-sysid`` ``N[,N...]`` (1-255 each, not our own 1), or why not."""
    out = set()
    for item in text.split(","):
        item = item.strip()
        if not re.fullmatch(r"[0-9]+", item) or not 2 <= int(item) <= 255:
            return f"--allow-sysid {text!r}: expected system ids 2-255 separated by commas"
        out.add(int(item))
    return frozenset(out)


def check_args(args: argparse.Namespace) -> str | None:
    """The first command-line value out of range (or None)."""
    if (bad := check_connection(args.mavlink)) is not None:
        return bad
    if not args.speed > 0:
        return f"--speed must be > 0 (got {args.speed})"
    if not args.speed <= MAX_SPEED:
        return f"--speed must be at most {MAX_SPEED:g} (got {args.speed:g})"
    if args.duration is not None and not 0 < args.duration < math.inf:
        return f"--duration must be a finite number of seconds > 0 (got {args.duration:g})"
    lo, hi = PHYSICS_RATE_HZ
    if args.physics_rate is not None and not lo <= args.physics_rate <= hi:
        return f"--physics-rate must be within {lo:g}-{hi:g} Hz (got {args.physics_rate:g})"
    return None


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
        "--config",
        metavar="FILE",
        help=f"vehicle YAML (default: the package's {DEFAULT_VEHICLE}, whatever the cwd)",
    )
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (disturbances, sensors...)")
    p.add_argument("--personality", choices=("px4", "ardupilot"), default="px4")
    p.add_argument(
        "--firmware",
        action="store_true",
        help="behave as the real firmware does (estimator rate, land detector, EVENTs, "
        "arming delay, thrust curves...: docs/mavlink_sim.md)",
    )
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
        help=f"real-time factor of the wall-clock pacing, > 0 and <= {MAX_SPEED:g} (default 1)",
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
        help="lockstep control rate, 1-5000 Hz like parameter SIM_CTRL_HZ (default: the "
        "scenario's controller_rate_hz, else the vehicle file's controller.rate_hz); in "
        "lockstep the physics rate must be a whole multiple of it",
    )
    p.add_argument(
        "--lockstep-timeout",
        type=float,
        metavar="S",
        help="wall seconds without a setpoint after which lockstep runs in real time "
        "(default 0.5: mcopter_sim.mavlink.server.LOCKSTEP_TIMEOUT_S)",
    )
    p.add_argument(
        "--physics-rate",
        type=float,
        metavar="HZ",
        help=f"RK4 rate, {PHYSICS_RATE_HZ[0]:g}-{PHYSICS_RATE_HZ[1]:g} Hz (default: the "
        "scenario's physics_rate_hz, else 1000)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of turbulence and sensor noise")
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="stop after this much simulated time (finite, > 0)",
    )
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a vehicle parameter at boot, e.g. --param GUID_OPTIONS=8 (repeatable)",
    )
    p.add_argument(
        "--allow-sysid",
        metavar="N[,N]",
        help="MAVLink systems whose commands and setpoints are obeyed (default: the first "
        "system that sends a frame); frames of others are counted (SIM_ERR_SOURCE), ignored",
    )
    key = p.add_mutually_exclusive_group()
    key.add_argument(
        "--signing-key-file",
        metavar="FILE",
        help="MAVLink 2 signing: sign every frame, accept only frames signed with this key "
        "(64 hex digits, 32 raw bytes or a passphrase, as mcopter-offboard fly)",
    )
    key.add_argument(
        "--signing-key-env", metavar="VAR", help="the signing key from environment variable VAR"
    )
    p.add_argument("--quiet", action="store_true", help="no start-up / exit summary")
    return p


def _control_rate(
    args: argparse.Namespace, vehicle_file: VehicleFile, scenario: ScenarioConfig | None
) -> tuple[float, str | None]:
    """The lockstep control rate [Hz] (--rate, else the scenario's, else the vehicle
    file's) and why it, or the scenario's physics rate, is out of range (None: fine)."""
    from .mavlink.core import CTRL_HZ_RANGE

    rate, source = args.rate, "--rate"
    if rate is None and scenario is not None:
        rate, source = scenario.controller_rate_hz, "scenario controller_rate_hz"
    if rate is None:
        rate, source = vehicle_file.controller.rate_hz, "vehicle file controller.rate_hz"
    lo, hi = CTRL_HZ_RANGE
    if not lo <= rate <= hi:
        return rate, f"{source} must be within {lo:g}-{hi:g} Hz like SIM_CTRL_HZ (got {rate:g})"
    lo, hi = PHYSICS_RATE_HZ
    from_scenario = args.physics_rate is None and scenario is not None
    physics = scenario.physics_rate_hz if from_scenario else None
    if physics is not None and not lo <= physics <= hi:
        return rate, f"scenario physics_rate_hz must be within {lo:g}-{hi:g} Hz (got {physics:g})"
    return rate, None


def _params(items: list[str]) -> dict[str, float] | str:
    """``--param NAME=VALUE`` items as a dict, or the message for the first bad one."""
    params: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            params[name.strip()] = float(value) if sep else float("nan")
        except ValueError:
            return f"--param {item!r}: expected NAME=NUMBER"
    return params


def _error(msg: str) -> int:
    print(f"mcopter-sim: error: {msg}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if (bad := check_args(args)) is not None:
        return _error(bad)
    from mcopter_offboard.config import ConfigError, load_scenario, load_vehicle_file
    from mcopter_offboard.config.scenario import whole_multiple

    allow = None if args.allow_sysid is None else parse_sysids(args.allow_sysid)
    if isinstance(allow, str):
        return _error(allow)
    config = Path(args.config) if args.config is not None else default_vehicle()
    if isinstance(config, str):
        return _error(config)
    from mcopter_offboard.signing import SigningKeyError, load_signing_key

    try:
        key = load_signing_key(key_file=args.signing_key_file, key_env=args.signing_key_env)
    except SigningKeyError as exc:
        return _error(str(exc))
    try:
        vehicle_file = load_vehicle_file(config)
        scenario = load_scenario(Path(args.scenario)) if args.scenario else None
    except ConfigError as exc:
        return _error(str(exc))
    from .mavlink import SimServer, VehicleCore

    rate, bad = _control_rate(args, vehicle_file, scenario)
    if bad is not None:
        return _error(bad)
    params = _params(args.param)
    if isinstance(params, str):
        return _error(params)
    try:
        core = VehicleCore(
            vehicle_file.vehicle,
            scenario,
            personality=args.personality,
            seed=args.seed,
            physics_rate_hz=args.physics_rate,
            control_rate_hz=rate,
            params=params,
            allow_sysids=allow,
            signing_key=key,
            firmware=args.firmware,
        )
        ctrl_hz, phys_hz = core.params.get("SIM_CTRL_HZ"), 1.0 / core.dt_s
        if args.lockstep and not whole_multiple(phys_hz, ctrl_hz):
            return _error(
                f"physics rate ({phys_hz:g} Hz) must be a whole multiple of the lockstep "
                f"control rate ({ctrl_hz:g} Hz: --rate / SIM_CTRL_HZ)"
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
        who = "first system" if allow is None else "systems " + ",".join(map(str, sorted(allow)))
        print(
            f"mcopter-sim: {args.personality} vehicle {vehicle_file.vehicle.name} on "
            f"{args.mavlink}, {mode}, obeying the {who}{', signed' if key else ''}",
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
            f"setpoints {c.setpoints} (duplicates {c.duplicate}), not obeyed {c.source}, "
            f"bad signature {c.signature}, over rate {c.rate}, over work bound {c.flood}, "
            f"sent {c.sent}",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
