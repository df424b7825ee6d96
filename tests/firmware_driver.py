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

``firmware_driver.py --probe CONN`` instead asks the vehicle, as an onboard client, what
``mcopter-sim --firmware`` must answer alike (tests/test_firmware.py runs it against both):
SET_MESSAGE_INTERVAL ODOMETRY 4 ms -> the ACK's result and the ODOMETRY rate over 2 s of
vehicle time (stamps); PX4 only: DO_SET_MODE OFFBOARD without setpoints, then an arm ->
each ACK's result, the EVENT ids and the STATUSTEXTs of the second after. One JSON line.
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
from collections.abc import Callable

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

LIFTOFF_TEXT = "lift-off at"
M = mavutil.mavlink
PROBE_TIMEOUT_S = 10.0
#: after fly ends, the monitor waits this long for a HEARTBEAT that shows the end state [s]
CONFIRM_S = 5.0


def _pump(mav, seconds: float, heartbeat_every_s: float = 1.0) -> list:
    """Everything the vehicle (system 1) sends for ``seconds``, our HEARTBEAT at 1 Hz."""
    got, end, beat = [], time.monotonic() + seconds, 0.0
    while (now := time.monotonic()) < end:
        if now >= beat:
            mav.mav.heartbeat_send(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            beat = now + heartbeat_every_s
        msg = mav.recv_match(blocking=True, timeout=0.05)
        if msg is not None and msg.get_type() != "BAD_DATA":
            got.append(msg)
    return got


def _ack(msgs: list, command: int) -> int | None:
    acks = [m for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == command]
    return acks[0].result if acks else None


def leave_realtime() -> Callable[[], None]:
    """Move this process from the real-time class it was started in (test_firmware.REALTIME)
    to the normal one, and return what puts a child (fly) back: the driver parses the whole
    GCS stream (84 % of a core was seen), and a busy FIFO thread starved fly on its core for
    294 s. Nothing to do when started in the normal class."""
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    if policy != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))

    def restore() -> None:
        if policy != os.SCHED_OTHER:
            os.sched_setscheduler(0, policy, param)

    return restore


def probe(connect: str) -> dict:
    """The answers of ``--probe`` (see the module docstring)."""
    leave_realtime()
    mav = mavutil.mavlink_connection(connect, source_system=255, source_component=191)
    first = _pump(mav, 0.0)
    t_end = time.monotonic() + PROBE_TIMEOUT_S
    while not any(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1 for m in first):
        if time.monotonic() > t_end:
            return {"error": "no HEARTBEAT"}
        first = _pump(mav, 0.5)
    px4 = next(m for m in first if m.get_type() == "HEARTBEAT").autopilot == M.MAV_AUTOPILOT_PX4
    mav.mav.command_long_send(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                              M.MAVLINK_MSG_ID_ODOMETRY, 4000, 0, 0, 0, 0, 0)  # fmt: skip
    msgs = _pump(mav, 3.0)
    odo = [m.time_usec * 1e-6 for m in msgs if m.get_type() == "ODOMETRY"]
    odo = [t for t in odo if t >= odo[-1] - 2.0] if odo else []
    out: dict = {
        "px4": px4,
        "odometry_interval_result": _ack(msgs, M.MAV_CMD_SET_MESSAGE_INTERVAL),
        "odometry_hz": (len(odo) - 1) / (odo[-1] - odo[0]) if len(odo) > 2 else 0.0,
    }
    if px4:
        custom = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        for name, command, params in (
            ("offboard", M.MAV_CMD_DO_SET_MODE, (custom, 6)),
            ("arm", M.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0)),
        ):
            mav.mav.command_long_send(1, 1, command, 0, *params, 0, 0, 0, 0, 0)
            msgs = _pump(mav, 1.0)
            out[f"{name}_result"] = _ack(msgs, command)
            out[f"{name}_events"] = [
                int.from_bytes(bytes(m.get_msgbuf())[10:14], "little")
                for m in msgs
                if m.get_type() in ("UNKNOWN_410", "EVENT")
            ]
            out[f"{name}_statustexts"] = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    return out


def main() -> int:
    if sys.argv[1:2] == ["--probe"]:
        print(json.dumps(probe(sys.argv[2])), flush=True)
        return 0
    ap = argparse.ArgumentParser()
    ap.add_argument("--monitor", required=True, help="passive pymavlink connection")
    ap.add_argument("--signal", choices=("none", "SIGINT", "SIGKILL"), default="none")
    ap.add_argument("--after", type=float, default=5.0, help="s after lift-off")
    ap.add_argument("--watch", type=float, default=60.0, help="s to watch after the signal")
    ap.add_argument("--limit", type=float, default=240.0, help="s for the whole run")
    ap.add_argument("fly", nargs=argparse.REMAINDER, help="-- fly arguments")
    args = ap.parse_args()
    fly_args = args.fly[1:] if args.fly[:1] == ["--"] else args.fly
    realtime_child = leave_realtime()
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
    proc = subprocess.Popen(fly_args, stderr=subprocess.PIPE, text=True, preexec_fn=realtime_child)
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
