"""Runs one ``mcopter-offboard fly`` beside a real autopilot SITL and watches the vehicle.

Started as the COMMAND of a ``../shared/firmware/*/run`` launcher (so inside its network
namespace): it starts ``fly`` with the arguments after ``--``, listens on a second,
passive MAVLink link (``--monitor``, a port the flight does not use; it sends nothing, so
the autopilot does not take it for a GCS), optionally interrupts ``fly`` (SIGINT) or kills
it (SIGKILL) once it reports lift-off plus ``--after`` seconds, and keeps watching until the
vehicle is disarmed or ``--watch`` seconds have passed. Prints one JSON line on stdout:
``fly_exit`` (None: killed), ``fly_stderr``, ``armed_at_end``, ``disarmed_after_kill_s``
(from the kill or interrupt to the first disarmed HEARTBEAT), ``max_height_m`` (of
LOCAL_POSITION_NED above its first sample, ENU up). Every wait is bounded in time.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

LIFTOFF_TEXT = "lift-off at"
#: after fly ends, the monitor waits this long for a HEARTBEAT that shows the end state [s]
CONFIRM_S = 5.0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--monitor", required=True, help="passive pymavlink connection")
    ap.add_argument("--signal", choices=("none", "SIGINT", "SIGKILL"), default="none")
    ap.add_argument("--after", type=float, default=5.0, help="s after lift-off")
    ap.add_argument("--watch", type=float, default=60.0, help="s to watch after the signal")
    ap.add_argument("--limit", type=float, default=240.0, help="s for the whole run")
    ap.add_argument("fly", nargs=argparse.REMAINDER, help="-- fly arguments")
    args = ap.parse_args()
    fly_args = args.fly[1:] if args.fly[:1] == ["--"] else args.fly
    mon = mavutil.mavlink_connection(args.monitor, source_system=250)
    seen = {"armed": None, "z0": None, "zmax": 0.0, "disarmed_mono": None}

    def watch() -> None:
        while not stop.is_set():
            msg = mon.recv_match(type=["HEARTBEAT", "LOCAL_POSITION_NED"], timeout=0.2)
            if msg is None or msg.get_srcSystem() != 1:
                continue
            if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
                armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                if seen["armed"] and not armed:
                    seen["disarmed_mono"] = time.monotonic()
                seen["armed"] = armed
            elif msg.get_type() == "LOCAL_POSITION_NED":
                if seen["z0"] is None:
                    seen["z0"] = -msg.z
                seen["zmax"] = max(seen["zmax"], -msg.z - seen["z0"])

    stop = threading.Event()
    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    proc = subprocess.Popen(fly_args, stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()
    t_end = time.monotonic() + args.limit
    signalled_mono = None
    lifted_mono = None
    while proc.poll() is None and time.monotonic() < t_end:
        time.sleep(0.05)
        if lifted_mono is None and any(LIFTOFF_TEXT in line for line in lines):
            lifted_mono = time.monotonic()
        due = lifted_mono is not None and time.monotonic() - lifted_mono >= args.after
        if args.signal != "none" and due and signalled_mono is None:
            proc.send_signal(getattr(signal, args.signal))
            signalled_mono = time.monotonic()
            seen["disarmed_mono"] = None
            if args.signal == "SIGKILL":
                break
    if proc.poll() is None and args.signal != "SIGKILL":
        proc.kill()  # over the time limit
    proc.wait(timeout=10)
    if signalled_mono is not None:
        deadline = signalled_mono + args.watch
        while time.monotonic() < deadline and seen["disarmed_mono"] is None:
            time.sleep(0.1)
    deadline = time.monotonic() + CONFIRM_S  # the monitor's own HEARTBEAT (1 Hz) of the end
    while time.monotonic() < deadline and seen["armed"] is not False:
        time.sleep(0.1)
    stop.set()
    watcher.join(timeout=2)
    reader.join(timeout=2)
    disarmed = seen["disarmed_mono"]
    out = {
        "fly_exit": None if args.signal == "SIGKILL" else proc.returncode,
        "fly_stderr": "".join(lines),
        "signalled": signalled_mono is not None,
        "armed_at_end": seen["armed"],
        "disarmed_after_signal_s": (
            disarmed - signalled_mono if disarmed and signalled_mono else None
        ),
        "max_height_m": seen["zmax"],
    }
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
