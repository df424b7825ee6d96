"""Speed and rates of the MAVLink simulator (numbers for docs/benchmarks.md).

    .venv/bin/python bench/mavlink_sim.py [--seconds 20] [--repeat 3]

1. Lockstep over UDP: a pymavlink client at 250 Hz (one SET_ATTITUDE_TARGET per fresh
   LOCAL_POSITION_NED, altitude PD) hovering the paper quad at 1 m, physics 1 kHz:
   simulated seconds per wall second, client and simulator in one process (two threads,
   one GIL) and with the simulator as a separate ``mcopter-sim`` process.
2. The core alone (no sockets, no client): simulated seconds per wall second of the same
   hover with setpoints fed in-process every 4 ms (what the endpoint costs on top of the
   plant).
3. Real time: every default stream's rate at the client, over 5 wall seconds.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ["MAVLINK20"] = "1"
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the loopback client of the tests

from mavclient import LockstepPilot, MavClient, free_udp_port, serve  # noqa: E402

from mcopter_offboard.config import load_vehicle_file  # noqa: E402
from mcopter_sim.mavlink.core import VehicleCore  # noqa: E402
from mcopter_sim.mavlink.dialect import mavlink  # noqa: E402
from mcopter_sim.mavlink.streams import DEFAULT_RATES_HZ  # noqa: E402

CONFIG = str(ROOT / "configs" / "paper_quad.yaml")


def _hover_speed(client: MavClient, seconds: float) -> float:
    """Take off, hover 2 s at 1 m, then simulated seconds per wall second over ``seconds``."""
    pilot = LockstepPilot.take_off(client)
    pilot.fly(2.0, 1.0)
    t0, w0 = pilot.t_ms, time.monotonic()
    pilot.fly(seconds, 1.0)
    return (pilot.t_ms - t0) / 1000.0 / (time.monotonic() - w0)


def lockstep_in_process(seconds: float) -> float:
    """Lockstep over UDP, client and simulator in this process: sim s per wall s."""
    core = VehicleCore(load_vehicle_file(CONFIG).vehicle)
    with serve(core, lockstep=True) as (_, client):
        return _hover_speed(client, seconds)


def lockstep_subprocess(seconds: float) -> float:
    """Lockstep over UDP with ``mcopter-sim`` as a separate process: sim s per wall s."""
    port = free_udp_port()
    client = MavClient(port)
    exe = shutil.which("mcopter-sim", path=os.path.dirname(sys.executable))
    cmd = [exe] if exe else [sys.executable, "-m", "mcopter_sim.cli"]
    cmd += ["--mavlink", f"udpout:127.0.0.1:{port}", "--config", CONFIG, "--lockstep", "--quiet"]
    proc = subprocess.Popen(cmd)
    try:
        return _hover_speed(client, seconds)
    finally:
        proc.terminate()
        proc.wait(10)
        client.close()


def core_alone(seconds: float) -> float:
    core = VehicleCore(load_vehicle_file(CONFIG).vehicle)
    tx = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    u = core.autopilot.true_hover_thrust()

    def setpoint() -> bytes:
        return bytes(tx.set_attitude_target_encode(0, 1, 1, 7, [1, 0, 0, 0], 0, 0, 0, u).pack(tx))

    core.receive(setpoint())
    core.autopilot.set_mode(core.autopilot.mode, core.t_s)
    for _ in range(10):
        core.receive(setpoint())
        core.advance(0.004)
    core.receive(bytes(tx.command_long_encode(1, 1, 176, 0, 1, 6, 0, 0, 0, 0, 0).pack(tx)))
    core.receive(bytes(tx.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(tx)))
    n = round(seconds / 0.004)
    w0 = time.perf_counter()
    for _ in range(n):
        core.receive(setpoint())
        core.advance(0.004)
        core.take_output()
    return n * 0.004 / (time.perf_counter() - w0)


def realtime_rates(seconds: float = 5.0) -> tuple[dict[str, float], float, int]:
    core = VehicleCore(load_vehicle_file(CONFIG).vehicle)
    with serve(core) as (server, client):
        client.wait("HEARTBEAT", 5.0)
        time.sleep(0.3)
        while client.recv(0.0) is not None:  # what queued meanwhile
            pass
        counts: dict[str, int] = {}
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            msg = client.recv(0.05)
            if msg is not None:
                counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
        wall = time.monotonic() - t0
        return {k: v / wall for k, v in counts.items()}, wall, server.overruns


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    runs = {
        "lockstep, client + sim in one process (UDP)": lockstep_in_process,
        "lockstep, mcopter-sim subprocess (UDP)": lockstep_subprocess,
        "core alone, no sockets": core_alone,
    }
    print("| run | simulated s per wall s (median, min-max) |")
    print("| --- | --- |")
    for name, fn in runs.items():
        xs = [fn(args.seconds) for _ in range(args.repeat)]
        print(f"| {name} | {statistics.median(xs):.2f} ({min(xs):.2f}-{max(xs):.2f}) |")
    rates, wall, overruns = realtime_rates()
    print(f"\nreal time, {wall:.1f} s at the client, overruns {overruns}:\n")
    print("| message | configured Hz | measured Hz |")
    print("| --- | --- | --- |")
    for name, rate in DEFAULT_RATES_HZ.items():
        if rate > 0:
            print(f"| {name} | {rate:g} | {rates.get(name, 0.0):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
