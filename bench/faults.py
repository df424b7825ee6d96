"""Issue 10's fault table: every fault, hostile frame and bad input of the issue against the
paper square over loopback, written to docs/reliability.md.

    .venv/bin/python bench/faults.py [--rows NAME,NAME...] [--out out/faults]
                                     [--write docs/reliability.md | --no-write]

Each flight is ``mcopter-offboard fly`` (configs/paper_quad.yaml, the paper square with
``max_state_age_s`` 0.3 s as ``mcopter-offboard demo`` flies it in lockstep) against
``mcopter-sim --lockstep`` through the fault-injecting proxy of ``tests/faultproxy.py``
(loss, delay, jitter, reordering, duplication, corruption, bursts; forged frames injected
from the vehicle's own address, or sent by a third party from its own socket). Faults and
forgeries are timed on the vehicle's clock (the trajectory starts at about 4.3 s), so the
flights do not depend on the wall clock or the load. Only 127.0.0.1 is bound or sent to.

The full-disk row mounts a 1 MiB tmpfs (root only; the row says SKIP and why otherwise).
Exit codes: docs/offboard.md, "Safety". Writes the table between the
``<!-- faults:begin -->`` / ``<!-- faults:end -->`` markers (the whole file if new).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import datetime
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import faultproxy as fp  # noqa: E402
from faultproxy import Encoder, FaultProxy, Faults, Flight, HostileSender  # noqa: E402

from mcopter_offboard.offboard.link.mav import mavlink  # noqa: E402

M = mavlink
DOC = ROOT / "docs/reliability.md"
BEGIN, END = "<!-- faults:begin -->", "<!-- faults:end -->"
FORCE = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: force (in the air)
T_FAULT_S = 8.0  # vehicle time of the faults: on the square (trajectory from ~4.3 s)
EXE = fp.FLY_EXE
#: Tracking "as nominal": within 10 % + 0.5 mm of the nominal flight's RMSE (the SITL
#: tests' tolerance against the in-process run).
RMSE_REL, RMSE_ABS_MM = 1.1, 0.5


@dataclasses.dataclass
class Row:
    fault: str
    expected: str
    observed: str
    ok: bool | None  # None: skipped

    @property
    def verdict(self) -> str:
        return "SKIP" if self.ok is None else ("OK" if self.ok else "FAIL")


# -- helpers -------------------------------------------------------------------------------
def summary(f: Flight) -> str:
    """exit code, outcome, the vehicle at the end."""
    out = f.meta.get("outcome", "no meta.json")
    code = "killed at the time-out" if f.returncode is None else f"exit {f.returncode}"
    armed = {True: "armed", False: "disarmed", None: "no HEARTBEAT"}[f.armed_at_end]
    return f"{code}, {out}, {armed} at {f.height_at_end_m:.2f} m"


def on_ground_disarmed(f: Flight) -> bool:
    return f.armed_at_end is False and abs(f.height_at_end_m) < 0.05


def clean(f: Flight) -> bool:
    return "Traceback" not in f.stderr and "Traceback" not in f.sim_stderr


def landed(f: Flight) -> bool:
    return f.returncode == 0 and f.meta.get("outcome") == "landed" and on_ground_disarmed(f)


def as_nominal(f: Flight, nominal: Flight) -> bool:
    rmse, ref = f.metrics.get("rmse_mm", math.inf), nominal.metrics["rmse_mm"]
    full = f.metrics.get("trajectory_s", 0.0) >= 20.0
    return full and rmse <= RMSE_REL * ref + RMSE_ABS_MM


def rmse(f: Flight) -> str:
    r = f.metrics.get("rmse_mm")
    return "no trajectory" if r is None else f"RMSE {r:.2f} mm"


def flight_row(
    fault: str,
    expected: str,
    f: Flight,
    ok: bool,
    key: str,
) -> Row:
    return Row(fault, expected, f"{summary(f)}; {key}", ok and clean(f))


def at_fault(action: Callable[[FaultProxy], None]) -> Callable:
    """A ``run_flight`` set-up that runs ``action(proxy)`` at :data:`T_FAULT_S`."""

    def setup(proxy: FaultProxy, _fly: subprocess.Popen, _sim: subprocess.Popen) -> None:
        proxy.at(T_FAULT_S, lambda: action(proxy))

    return setup


# -- rows ----------------------------------------------------------------------------------
def row_nominal(work: Path, nominal: Flight) -> Row:
    f = nominal
    return flight_row(
        "none (the reference flight)", "landed, exit 0", f, landed(f) and as_nominal(f, f),
        f"{rmse(f)}, {f.meta.get('timing', {}).get('cycles')} cycles, sim sent "
        f"{f.sim_counters.get('sent')} frames",
    )  # fmt: skip


def row_full_disk(work: Path, nominal: Flight) -> Row:
    fault = "full disk mid-flight (--log on a 1 MiB tmpfs)"
    expected = "lands, exit 0, disarmed; one warning; the log readable to the failure"
    mnt = work / "tmpfs"
    mnt.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0:
        return Row(fault, expected, "not root: cannot mount a tmpfs", None)
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
        capture_output=True, text=True,
    )  # fmt: skip
    if r.returncode != 0:
        return Row(fault, expected, f"mount failed: {r.stderr.strip()}", None)
    try:
        f = fp.run_flight(work, log_dir=mnt / "log")
        used = shutil.disk_usage(mnt)
        rows = f.metrics.get("rows", 0)
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)
    warnings = [x for x in f.stderr.splitlines() if "warning" in x.lower()]
    ok = f.returncode == 0 and on_ground_disarmed(f) and used.free < 64 * 1024 and rows > 0
    ok = ok and len(warnings) >= 1
    return flight_row(
        fault, expected, f, ok,
        f"disk {used.used // 1024} of {used.total // 1024} KiB used, {len(warnings)} warning "
        f"line(s) ({warnings[0].split(': ', 1)[-1][:90] if warnings else ''}), "
        f"{rows:.0f} log rows readable",
    )  # fmt: skip


def delay_row(ms: float) -> Callable[[Path, Flight], Row]:
    def run(work: Path, nominal: Flight) -> Row:
        d = ms / 1e3
        f = fp.run_flight(work, to_client=Faults(delay_s=d), to_vehicle=Faults(delay_s=d))
        lat = f.meta.get("link_latency_max_s", math.nan) * 1e3
        key = f"link latency max {lat:.1f} ms, {rmse(f)}"
        if ms < 15:
            ok = landed(f) and as_nominal(f, nominal)
            expected = "landed, exit 0, tracking as nominal (lockstep), latency < 30 ms"
        else:
            ok = f.returncode == 10 and on_ground_disarmed(f)
            expected = "latency monitor: hold, land, exit 10 (not 'landed, exit 0')"
        return flight_row(f"{ms:g} ms one-way delay each way", expected, f, ok, key)

    return run


def row_forged_disarm(work: Path, nominal: Flight) -> Row:
    hostile = HostileSender()
    enc = Encoder(42, 1)
    frame = enc.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE)
    try:
        f = fp.run_flight(
            work,
            setup=at_fault(lambda p: hostile.repeat(lambda k: frame, p.vehicle_addr, 50, 1.0)),
        )
    finally:
        hostile.close()
    low = f.metrics.get("min_height_traj_m", math.nan)
    ok = landed(f) and as_nominal(f, nominal) and f.sim_counters.get("not_obeyed", 0) >= 10
    return flight_row(
        "forced disarm in the air from sysid 42 (50/s for 1 s)",
        "ignored (counted), landed, exit 0", f, ok,
        f"{hostile.sent} sent, sim not obeyed {f.sim_counters.get('not_obeyed')}, lowest on "
        f"the trajectory {low:.2f} m, {rmse(f)}",
    )  # fmt: skip


def row_foreign_setpoints(work: Path, nominal: Flight) -> Row:
    hostile = HostileSender()
    enc = Encoder(42, 1)
    frame = enc.attitude_target(0.0, (0.966, 0.259, 0.0, 0.0))  # 30 deg roll, no thrust
    try:
        f = fp.run_flight(
            work,
            setup=at_fault(lambda p: hostile.repeat(lambda k: frame, p.vehicle_addr, 250, 2.0)),
        )
    finally:
        hostile.close()
    ok = landed(f) and as_nominal(f, nominal) and f.sim_counters.get("not_obeyed", 0) >= 100
    return flight_row(
        "SET_ATTITUDE_TARGET from sysid 42 (250/s for 2 s: 30 deg roll, zero thrust)",
        "not followed (counted), landed, exit 0, tracking as nominal", f, ok,
        f"{hostile.sent} sent, sim not obeyed {f.sim_counters.get('not_obeyed')}, {rmse(f)}",
    )  # fmt: skip


KEY_ENV = {"MCOPTER_FAULTS_KEY": "correct horse battery staple"}


def row_unsigned_to_signed(work: Path, nominal: Flight) -> Row:
    hostile = HostileSender()
    enc = Encoder(42, 1)
    frame = enc.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE)
    f = fp.run_flight(
        work / "fly", sim_args=("--signing-key-env", "MCOPTER_FAULTS_KEY"), env=KEY_ENV,
        timeout_s=120,
    )  # fmt: skip
    # and a signed flight while an unsigned third party commands a disarm in the air
    g = fp.run_flight(
        work / "third",
        sim_args=("--signing-key-env", "MCOPTER_FAULTS_KEY"),
        fly_args=("--signing-key-env", "MCOPTER_FAULTS_KEY"),
        env=KEY_ENV,
        setup=at_fault(lambda p: hostile.repeat(lambda k: frame, p.vehicle_addr, 50, 1.0)),
    )
    hostile.close()
    bad_f, bad_g = f.sim_counters.get("bad_signature", 0), g.sim_counters.get("bad_signature", 0)
    never_armed = not any(c == M.MAV_CMD_COMPONENT_ARM_DISARM for c, _ in f.notes["acks"])
    ok = f.returncode == 2 and never_armed and f.armed_at_end is False and bad_f > 0
    ok = ok and landed(g) and bad_g >= 10 and clean(g)
    return flight_row(
        "unsigned commands to a signed simulator (fly without a key; a third party's "
        "unsigned disarm in a signed flight)",
        "fly: exit 2, never armed; third party: rejected, the flight lands, exit 0", f, ok,
        f"sim bad signature {bad_f}, no command acknowledged: {never_armed}; signed flight "
        f"with the unsigned disarm: {summary(g)}, bad signature {bad_g}",
    )  # fmt: skip


def row_signed(work: Path, nominal: Flight) -> Row:
    f = fp.run_flight(
        work,
        sim_args=("--signing-key-env", "MCOPTER_FAULTS_KEY"),
        fly_args=("--signing-key-env", "MCOPTER_FAULTS_KEY"),
        env=KEY_ENV,
    )
    c = f.sim_counters
    ok = landed(f) and as_nominal(f, nominal) and c.get("bad_signature") == 0
    ok = ok and f.meta.get("signed") is True
    return flight_row(
        "fly with a key against the signed simulator", "landed, exit 0, no rejected frame", f,
        ok, f"sim bad signature {c.get('bad_signature')}, fly rejected signatures "
        f"{f.meta.get('link', {}).get('rejected_signatures')}, {rmse(f)}",
    )  # fmt: skip


def _forge_odometry(changes: Callable[[object], dict]) -> Callable[[FaultProxy], None]:
    enc = Encoder(1, 1)

    def act(p: FaultProxy) -> None:
        like = p.last_odometry
        p.inject("down", enc.odometry(like, **changes(like)))

    return act


def row_time_jump(work: Path, nominal: Flight) -> Row:
    f = fp.run_flight(work, setup=at_fault(_forge_odometry(lambda o: {"time_usec": 10**15})))
    n = f.meta.get("states_implausible", 0)
    ok = landed(f) and as_nominal(f, nominal) and n >= 1
    return flight_row(
        "one ODOMETRY with time_usec = 1e15 (from the vehicle's address and ids)",
        "rejected and counted, landed, exit 0, the plan unmoved", f, ok,
        f"states implausible {n}, trajectory {f.metrics.get('trajectory_s', 0):.1f} s, "
        f"{rmse(f)}",
    )  # fmt: skip


def row_tilt_position(work: Path, nominal: Flight) -> Row:
    tilt = _forge_odometry(lambda o: {"q": [0.866, 0.5, 0.0, 0.0]})  # 60 deg roll
    jump = _forge_odometry(lambda o: {"x": o.x + 100.0})  # +100 m north

    def setup(p: FaultProxy, _fly: subprocess.Popen, _sim: subprocess.Popen) -> None:
        p.at(T_FAULT_S, lambda: tilt(p))
        p.at(T_FAULT_S + 2.0, lambda: jump(p))

    f = fp.run_flight(work, setup=setup)
    n = f.meta.get("states_implausible", 0)
    ok = landed(f) and as_nominal(f, nominal) and n >= 2
    return flight_row(
        "one forged ODOMETRY with a 60 deg tilt, one with +100 m (vehicle's address and ids)",
        "both rejected and counted, landed, exit 0", f, ok,
        f"states implausible {n}, faults {f.meta.get('faults')}, {rmse(f)}",
    )  # fmt: skip


def row_heartbeat_other_component(work: Path, nominal: Flight) -> Row:
    enc = Encoder(1, 2)  # sysid 1, another component
    frame = enc.heartbeat(3 << 16, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)  # POSCTL, disarmed
    f = fp.run_flight(
        work, setup=at_fault(lambda p: p.inject_repeat("down", lambda k: frame, 5, 2.0))
    )
    ok = landed(f) and as_nominal(f, nominal)
    return flight_row(
        "HEARTBEAT POSCTL disarmed from component 2 of the vehicle (5/s for 2 s)",
        "ignored, landed, exit 0",
        f,
        ok,
        f"injected {f.proxy['to_client']['injected']}, {rmse(f)}",
    )


def row_odometry_compid_42(work: Path, nominal: Flight) -> Row:
    enc = Encoder(1, 42)

    def act(p: FaultProxy) -> None:
        def make(k: int) -> bytes:
            o = p.last_odometry
            return enc.odometry(o, x=o.x + 1.5, y=o.y + 1.5)  # 2 m off: drags to the fence

        p.inject_repeat("down", make, 250, 3.0)

    f = fp.run_flight(work, setup=at_fault(act))
    ok = landed(f) and as_nominal(f, nominal)
    return flight_row(
        "ODOMETRY from compid 42 of the vehicle's system, 2 m off (250/s for 3 s)",
        "ignored, landed, exit 0, tracking as nominal",
        f,
        ok,
        f"injected {f.proxy['to_client']['injected']}, {rmse(f)}",
    )


def row_partial_frames(work: Path, nominal: Flight) -> Row:
    import random

    hostile, rng = HostileSender(), random.Random(5)
    enc = Encoder(255, 191)  # the companion's own ids, from another address

    def make(k: int) -> bytes:
        whole = enc.attitude_target(0.1)
        return whole[: rng.randrange(1, len(whole))]

    try:
        f = fp.run_flight(
            work, setup=at_fault(lambda p: hostile.repeat(make, p.vehicle_addr, 1000, 3.0))
        )
    finally:
        hostile.close()
    missed = f.meta.get("timing", {}).get("missed_deadlines", -1)
    ref = nominal.meta["timing"]["missed_deadlines"]
    ok = landed(f) and as_nominal(f, nominal) and missed <= 2 * ref + 50
    return flight_row(
        "partial frames from a second sender (1000/s for 3 s)",
        "the vehicle's frames untouched: landed, exit 0, tracking as nominal", f, ok,
        f"{hostile.sent} sent, sim bad frames {f.sim_counters.get('bad')}, missed deadlines "
        f"{missed} (nominal {ref}), {rmse(f)}",
    )  # fmt: skip


def row_flood(work: Path, nominal: Flight) -> Row:
    procs: list[subprocess.Popen] = []

    def act(p: FaultProxy) -> None:
        procs.append(fp.flood_process(p.vehicle_addr, 24000.0, 3.0))

    try:
        f = fp.run_flight(work, setup=at_fault(act))
    finally:
        sent = 0
        for proc in procs:
            out, _ = proc.communicate(timeout=30)
            sent += int(out.strip() or 0)
    c = f.sim_counters
    t_ratio = c.get("t_ms", 0) / max(nominal.sim_counters["t_ms"], 1)
    ok = (
        landed(f)
        and as_nominal(f, nominal)
        and c.get("over_rate", 0) + c.get("not_obeyed", 0) > 0.5 * sent
    )
    return flight_row(
        "command flood 24 k/s from sysid 42 for 3 s (its own process)",
        "bounded and counted; the clock and heartbeat go on: landed, exit 0", f, ok,
        f"{sent} sent, sim over rate {c.get('over_rate')}, not obeyed {c.get('not_obeyed')}, "
        f"sim time {t_ratio:.2f} x nominal, {rmse(f)}",
    )  # fmt: skip


STREAM_IDS = [
    M.MAVLINK_MSG_ID_ATTITUDE, M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    M.MAVLINK_MSG_ID_HIGHRES_IMU, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, M.MAVLINK_MSG_ID_ODOMETRY,
    M.MAVLINK_MSG_ID_GPS_RAW_INT, M.MAVLINK_MSG_ID_ATTITUDE_TARGET,
    M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED, M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
    M.MAVLINK_MSG_ID_TIMESYNC, M.MAVLINK_MSG_ID_VFR_HUD, M.MAVLINK_MSG_ID_SYS_STATUS,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, M.MAVLINK_MSG_ID_SYSTEM_TIME,
]  # fmt: skip


def row_interval_1us(work: Path, nominal: Flight) -> Row:
    enc = Encoder(255, 190)  # a GCS of the obeyed system, from fly's address

    def act(p: FaultProxy) -> None:
        for mid in STREAM_IDS:
            p.inject("up", enc.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, mid, 1))

    f = fp.run_flight(work, setup=at_fault(act))
    acks = [r for c, r in f.notes["acks"] if c == M.MAV_CMD_SET_MESSAGE_INTERVAL]
    denied = sum(r == M.MAV_RESULT_DENIED for r in acks)
    sent, ref = f.sim_counters.get("sent", 0), nominal.sim_counters["sent"]
    # per simulated second: a loaded run lasts longer in lockstep, and each of fly's re-sends
    # makes the simulator send its newest state again (1 us on 15 streams: 33x the frames)
    rate, ref_rate = (1e3 * c["sent"] / c["t_ms"] for c in (f.sim_counters, nominal.sim_counters))
    ok = landed(f) and as_nominal(f, nominal) and denied >= 15 and rate <= 1.2 * ref_rate
    return flight_row(
        "SET_MESSAGE_INTERVAL 1 us on 15 streams (in flight, the obeyed system)",
        "DENIED (shorter than the physics step); frames per simulated s as nominal (x1.2); "
        "landed, exit 0", f, ok,
        f"{denied} DENIED acks, sim sent {sent} frames in {f.sim_counters['t_ms'] / 1e3:.1f} s, "
        f"{rate:.0f}/s (nominal {ref} in {nominal.sim_counters['t_ms'] / 1e3:.1f} s, "
        f"{ref_rate:.0f}/s)",
    )  # fmt: skip


def row_interval_int32(work: Path, nominal: Flight) -> Row:
    enc = Encoder(255, 190)
    att = M.MAVLINK_MSG_ID_ATTITUDE

    def act(p: FaultProxy) -> None:
        p.inject("up", enc.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, att, 2**31 + 10))
        p.inject("up", enc.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, att, 3e9))

    def later(p: FaultProxy) -> None:
        p.inject("up", enc.command_long(M.MAV_CMD_GET_MESSAGE_INTERVAL, att))

    def setup(p: FaultProxy, _fly: subprocess.Popen, _sim: subprocess.Popen) -> None:
        p.at(T_FAULT_S, lambda: act(p))
        p.at(T_FAULT_S + 1.0, lambda: later(p))

    f = fp.run_flight(work, setup=setup)
    sets = [r for c, r in f.notes["acks"] if c == M.MAV_CMD_SET_MESSAGE_INTERVAL]
    gets = [r for c, r in f.notes["acks"] if c == M.MAV_CMD_GET_MESSAGE_INTERVAL]
    answers = [iv for mid, iv in f.notes["intervals"] if mid == att]
    denied = sum(r == M.MAV_RESULT_DENIED for r in sets)
    ok = landed(f) and denied >= 2 and M.MAV_RESULT_ACCEPTED in gets and bool(answers)
    ok = ok and all(-1 <= iv < 2**31 for iv in answers)
    return flight_row(
        "SET_MESSAGE_INTERVAL beyond int32 (2^31 + 10 us, 3e9 us), then GET",
        "DENIED; GET_MESSAGE_INTERVAL answered (ACCEPTED + MESSAGE_INTERVAL)", f, ok,
        f"{denied} of {len(sets)} set DENIED, get acks {gets}, MESSAGE_INTERVAL {answers}",
    )  # fmt: skip


def row_duplication(work: Path, nominal: Flight) -> Row:
    f = fp.run_flight(
        work, to_client=Faults(duplicate=0.5), to_vehicle=Faults(duplicate=0.5), seed=3
    )
    c, up = f.sim_counters, f.proxy["to_vehicle"]
    ok = (
        landed(f)
        and as_nominal(f, nominal)
        and c.get("setpoints", 0) <= 1.01 * (nominal.sim_counters["setpoints"])
    )
    return flight_row(
        "50 % duplication both ways (lockstep)",
        "each setpoint steps once: landed, exit 0, tracking as nominal", f, ok,
        f"{up['duplicated']} datagrams duplicated to the sim, sim setpoints "
        f"{c.get('setpoints')} (nominal {nominal.sim_counters['setpoints']}), duplicates "
        f"{c.get('duplicates')}, {rmse(f)}",
    )  # fmt: skip


def row_loss(work: Path, nominal: Flight) -> Row:
    results = []
    for seed in (0, 1, 2):
        f = fp.run_flight(
            work / f"seed{seed}", to_client=Faults(loss=0.5), to_vehicle=Faults(loss=0.5),
            seed=seed,
        )  # fmt: skip
        good = clean(f) and on_ground_disarmed(f) and f.returncode in (0, 2, 3, 4, 5)
        msg = f.meta.get("message") or ""
        results.append((good, f"seed {seed}: {summary(f)}{': ' + msg[:80] if msg else ''}"))
    return Row(
        "50 % loss both ways (3 seeds)",
        "lands (exit 0) or a documented failsafe; the vehicle ends disarmed on the ground",
        "; ".join(t for _, t in results),
        all(g for g, _ in results),
    )


def row_mixed(work: Path, nominal: Flight) -> Row:
    faults = Faults(loss=0.1, reorder=0.1, duplicate=0.05, corrupt=0.02, jitter_s=0.001)
    f = fp.run_flight(work, to_client=faults, to_vehicle=faults, seed=4)
    c = f.proxy
    return flight_row(
        "10 % loss, 10 % reordering, 5 % duplication, 2 % corrupted bytes, 1 ms jitter",
        "landed, exit 0", f, landed(f) and f.metrics.get("trajectory_s", 0) >= 20.0,
        f"corrupted {c['to_client']['corrupted'] + c['to_vehicle']['corrupted']}, reordered "
        f"{c['to_client']['reordered'] + c['to_vehicle']['reordered']}, fly bad data "
        f"{f.meta.get('link', {}).get('bad_data')}, sim bad {f.sim_counters.get('bad')}, "
        f"{rmse(f)}",
    )  # fmt: skip


def burst_row(seconds: float, codes: tuple[int, ...], expected: str) -> Callable:
    def run(work: Path, nominal: Flight) -> Row:
        f = fp.run_flight(
            work, to_client=Faults(burst_s=seconds), to_vehicle=Faults(burst_s=seconds),
            setup=at_fault(lambda p: p.start_burst("both")),
        )  # fmt: skip
        lost = f.proxy["to_client"]["burst_lost"] + f.proxy["to_vehicle"]["burst_lost"]
        ok = f.returncode in codes and clean(f)
        if 3 not in codes:
            ok = ok and on_ground_disarmed(f)
        return flight_row(
            f"burst of total loss, {seconds:g} s (wall) both ways", expected, f, ok,
            f"{lost} datagrams lost, faults {f.meta.get('faults')}",
        )  # fmt: skip

    return run


def row_sigkill(work: Path, nominal: Flight) -> Row:
    from mcopter_offboard.offboard.log.flightlog import load_log

    def setup(p: FaultProxy, fly: subprocess.Popen, _sim: subprocess.Popen) -> None:
        p.at(10.0, lambda: os.kill(fly.pid, signal.SIGKILL))

    f = fp.run_flight(work, setup=setup)
    log = work / "log"
    try:
        cols, meta = load_log(log)
        rows, outcome = len(cols["t_mono_s"]), meta.get("outcome")
        t_last = float(cols["t_vehicle_s"][-1])
    except Exception as exc:
        rows, outcome, t_last = 0, f"unreadable: {exc}", math.nan
    plot = subprocess.run([EXE, "plot", str(log), "--out", str(work / "plot")],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    one_line = plot.stdout.strip().splitlines()[:1]
    ok = f.returncode == -signal.SIGKILL and rows > 0 and outcome == "in_flight"
    ok = ok and plot.returncode == 0 and "Traceback" not in plot.stderr
    return Row(
        "SIGKILL of fly mid-trajectory (vehicle time 10 s)",
        "the controller log readable up to the last chunk; plot draws it",
        f"exit {f.returncode}; {rows} rows to vehicle time {t_last:.2f} s, outcome {outcome}; "
        f"plot exit {plot.returncode} ({one_line[0][:80] if one_line else ''})",
        ok,
    )


def row_bad_inputs(work: Path, nominal: Flight) -> Row:
    work.mkdir(parents=True, exist_ok=True)
    mission = fp.lockstep_mission(work / "mission.yaml")
    vehicle = fp.VEHICLE_PATH
    big = work / "big.yaml"
    with big.open("w") as out:
        out.write("name: big\n")
        line = "# " + "x" * 1021 + "\n"
        for _ in range(100 * 1024):
            out.write(line)
    dup = work / "dup.yaml"
    dup.write_text(mission.read_text() + "name: again\n")
    huge = work / "huge.yaml"
    huge.write_text(mission.read_text().replace("segment_time_s: 4.0", "segment_time_s: 1e300"))
    trunc = work / "trunc"
    trunc.mkdir(exist_ok=True)
    src = nominal_log_dir(nominal)
    shutil.copy(src / "meta.json", trunc / "meta.json")
    data = (src / "flight.npz").read_bytes()
    (trunc / "flight.npz").write_bytes(data[: len(data) // 2])
    fly = [EXE, "fly", "--connect", "udpin:127.0.0.1:9", "--config", str(vehicle), "--arm"]
    cases = {
        "100 MB mission YAML": [*fly, "--mission", str(big)],
        "duplicate key": [*fly, "--mission", str(dup)],
        "segment_time_s 1e300": [*fly, "--mission", str(huge)],
        "--log ''": [*fly, "--mission", str(mission), "--log", ""],
        "plot on a truncated flight.npz": [EXE, "plot", str(trunc), "--out", str(work / "p")],
    }
    parts, ok = [], True
    for name, cmd in cases.items():
        t0 = time.monotonic()
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120,
                           stdin=subprocess.DEVNULL)  # fmt: skip
        dt = time.monotonic() - t0
        lines = r.stderr.strip().splitlines()
        good = r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr and dt < 10
        ok = ok and good
        parts.append(f"{name}: exit {r.returncode}, {len(lines)} line(s), {dt:.1f} s"
                     + ("" if good else f" [{r.stderr.strip()[-120:]}]"))  # fmt: skip
    big.unlink()
    return Row(
        "bad inputs: 100 MB YAML, duplicate key, 1e300, --log '', plot on a truncated log",
        "each one line, exit 2, within seconds", "; ".join(parts), ok,
    )  # fmt: skip


def nominal_log_dir(nominal: Flight) -> Path:
    return Path(nominal.notes["log_dir"])


ROWS: dict[str, Callable[[Path, Flight], Row]] = {
    "nominal": row_nominal,
    "full_disk": row_full_disk,
    "delay_5ms": delay_row(5),
    "delay_20ms": delay_row(20),
    "delay_50ms": delay_row(50),
    "forged_disarm": row_forged_disarm,
    "foreign_setpoints": row_foreign_setpoints,
    "unsigned_to_signed": row_unsigned_to_signed,
    "signed": row_signed,
    "time_jump": row_time_jump,
    "tilt_position": row_tilt_position,
    "heartbeat_other_component": row_heartbeat_other_component,
    "odometry_compid_42": row_odometry_compid_42,
    "partial_frames": row_partial_frames,
    "flood": row_flood,
    "interval_1us": row_interval_1us,
    "interval_int32": row_interval_int32,
    "duplication_50": row_duplication,
    "loss_50": row_loss,
    "mixed": row_mixed,
    "burst_1s": burst_row(
        1.0,
        (4, 5),
        "stale-state hold (open loop 0.5 s); state back: land, exit 4, else the autopilot "
        "lands, exit 5; disarmed on the ground",
    ),
    "burst_3s": burst_row(3.0, (3,), "link lost: streaming stops, exit 3 (autopilot's failsafe)"),
    "sigkill": row_sigkill,
    "bad_inputs": row_bad_inputs,
}


def table(rows: list[Row], command: str, wall_s: float) -> str:
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        BEGIN,
        f"Generated {date} by `{command}` ({wall_s:.0f} s wall): "
        f"{sum(r.ok is True for r in rows)} OK, {sum(r.ok is False for r in rows)} FAIL, "
        f"{sum(r.ok is None for r in rows)} SKIP.",
        "",
        "| fault | expected | observed | verdict |",
        "| --- | --- | --- | --- |",
    ]
    for r in rows:
        cells = (r.fault, r.expected, r.observed, r.verdict)
        lines.append("| " + " | ".join(c.replace("|", "/").replace("\n", " ") for c in cells)
                     + " |")  # fmt: skip
    lines.append(END)
    return "\n".join(lines)


HEADER = """# Reliability: faults, hostile traffic and bad input (issue 10)

Every row of issue 10 against the paper square over loopback: `mcopter-offboard fly`
(configs/paper_quad.yaml, configs/missions/paper_square.yaml with `max_state_age_s` 0.3 s,
as `mcopter-offboard demo` flies lockstep) against `mcopter-sim --lockstep` through the
fault-injecting UDP proxy of `tests/faultproxy.py`. Faults start at vehicle time 8 s (on
the square; the trajectory starts at about 4.3 s); forged frames "from the vehicle's
address" are injected by the proxy as if the simulator sent them (only ids, signing and
plausibility can tell them apart), a "third party" sends from its own socket. Delays and
bursts are wall-clock; everything else runs on the lockstep vehicle clock. "As nominal":
the trajectory flown in full with an RMSE within 10 % + 0.5 mm of the reference flight's
(the simulator runs no disturbance scenario, so the reference is well under 1 mm).
Exit codes: docs/offboard.md, "Safety" (8 tracking, 9 ground, 10 latency, 11 plausibility).

Regenerate: `.venv/bin/python bench/faults.py` (about 10 minutes; `--rows a,b` for some).

"""


def write_doc(path: Path, block: str) -> None:
    text = path.read_text() if path.exists() else HEADER + BEGIN + "\n" + END + "\n"
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        text = head + block + tail
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rows", help=f"comma-separated subset of: {', '.join(ROWS)}")
    p.add_argument("--out", type=Path, default=ROOT / "out/faults")
    p.add_argument("--write", type=Path, default=DOC, help="markdown file (default %(default)s)")
    p.add_argument("--no-write", action="store_true")
    args = p.parse_args(argv)
    names = list(ROWS) if not args.rows else [n.strip() for n in args.rows.split(",")]
    if unknown := [n for n in names if n not in ROWS]:
        p.error(f"unknown rows {unknown}")
    if args.out.exists():
        shutil.rmtree(args.out)
    fp.LINK_LATENCY_S = None  # the mission's own 30 ms latency monitor (the tests relax it)
    t0 = time.monotonic()
    nominal = fp.run_flight(args.out / "nominal")
    nominal.notes["log_dir"] = str(args.out / "nominal" / "log")
    rows: list[Row] = []
    for name in names:
        t = time.monotonic()
        try:
            row = ROWS[name](args.out / name, nominal)
        except Exception as exc:
            row = Row(name, "-", f"harness error: {exc!r}", False)
        rows.append(row)
        print(f"{row.verdict:4} {name} ({time.monotonic() - t:.0f} s): {row.observed}",
              flush=True)  # fmt: skip
    cmd = "bench/faults.py" + (f" --rows {args.rows}" if args.rows else "")
    block = table(rows, f".venv/bin/python {cmd}", time.monotonic() - t0)
    (args.out / "rows.json").write_text(
        json.dumps([dataclasses.asdict(r) for r in rows], indent=2) + "\n"
    )
    if not args.no_write:
        write_doc(args.write, block)
        print(f"wrote {args.write}")
    return 0 if all(r.ok is not False for r in rows) else 1


if __name__ == "__main__":
    with contextlib.suppress(KeyboardInterrupt):
        sys.exit(main())
