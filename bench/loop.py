"""Offboard loop timing against ``mcopter-sim`` in real time (issue 6).

    .venv/bin/python bench/loop.py [--seconds 60] [--rate 250] [--output attitude]
                                   [--controller NAME] [--repeats 1] [--no-pin] [--no-spin]
                                   [--rt PRIO]

Starts ``mcopter-sim`` (PX4 personality, real time, no lockstep) as a subprocess sending to
a free port on 127.0.0.1, and flies with the real offboard process (in this process): take-off
to 1 m, a hover of ``--seconds`` at ``--rate``, landing. Over the hover only (the steady
part) it reports, from the flight log:

- latency: the monotonic time the state sample's datagram was picked up (before parsing)
  -> the time the setpoint frame was handed to the socket, p50 / p99 / max [ms];
- compute: cycle start (state parsed) -> setpoint handed to the socket [ms];
- missed deadlines: watchdog cycles, i.e. no fresh state within 1.5 control periods,
  split by cause: *skipped*, the simulator produced no sample for that period (the
  vehicle-clock gap between the fresh samples around it is 1.5 periods or more: its
  real-time pacing fell behind and skipped an emission); *late*, the next sample reached
  the host (kernel receive time) more than 1.5 periods after our previous cycle; *ours*,
  it arrived in time and our loop was late;
- the interval between state samples (the simulator's pacing, p50 / p99) and the state age;
- CPU time of this process per cycle, and the load average.

On a machine with two or more CPUs the simulator is pinned to one CPU and this process to
another (``--no-pin`` turns this off): on a vehicle the autopilot runs on its own flight
controller, not on the companion computer's cores, so sharing a core would measure the
simulator's load, not the loop. Pinned, the simulator busy-waits its pacing (``--spin``, on
its own CPU; ``--no-spin`` sleeps in ``select`` instead, whose wake-ups on this VM can come
several ms late and show up as late or skipped samples). ``--rt PRIO`` runs both
processes under SCHED_FIFO at that priority (as ``chrt -f PRIO`` would on a companion
computer; needs the privilege, else the run says so and goes on without).

Targets: latency p99 <= 2 ms, zero missed deadlines.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mcopter_offboard.commands.demo import stop_simulator  # noqa: E402
from mcopter_offboard.config import load_vehicle_file  # noqa: E402
from mcopter_offboard.config.mission import MissionConfig  # noqa: E402
from mcopter_offboard.control.registry import make_controller  # noqa: E402
from mcopter_offboard.offboard.mission.flight import FlyOptions  # noqa: E402
from mcopter_offboard.offboard.mission.plan import Phase  # noqa: E402
from mcopter_offboard.offboard.mission.session import fly_on_link, open_link  # noqa: E402

VEHICLE = ROOT / "configs/paper_quad.yaml"


def _mission(seconds: float) -> MissionConfig:
    return MissionConfig.model_validate(
        {
            "name": "bench_hover",
            "takeoff": {"climb_speed_m_s": 0.5, "settle_s": 1.0},
            "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, 1.0]},
            "trajectory_duration_s": seconds,
            "safety": {"geofence": {"min_m": [-2, -2, -1], "max_m": [2, 2, 3]}},
        }
    )


#: The CPUs this process may use at start (pinning narrows its own set, so read it once).
CPUS = sorted(os.sched_getaffinity(0))


def _pin(sim_pid: int) -> bool:
    """Simulator on the last CPU, this process on the others; False if not possible."""
    cpus = CPUS
    if len(cpus) < 2:
        return False
    os.sched_setaffinity(sim_pid, {cpus[-1]})
    os.sched_setaffinity(0, set(cpus[:-1]))
    return True


def _realtime(pids: tuple[int, ...], priority: int) -> bool:
    """SCHED_FIFO at ``priority`` for ``pids`` (0 = this process); False if refused."""
    try:
        for pid in pids:
            os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError):
        return False
    return True


def run_once(
    seconds: float, rate: float, output: str, controller: str, pin: bool, spin: bool, rt: int = 0
) -> dict:
    vehicle = load_vehicle_file(VEHICLE)
    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=None)
    cmd = [
        sys.executable, "-m", "mcopter_sim.cli", "--mavlink",
        f"udpout:127.0.0.1:{link.local_address[1]}", "--config", str(VEHICLE), "--quiet",
        *(["--spin"] if spin else []),
    ]  # fmt: skip
    sim = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    pinned = pin and _pin(sim.pid)
    realtime = rt > 0 and _realtime((sim.pid, 0), rt)
    if rt > 0 and not realtime:
        print(f"bench/loop.py: SCHED_FIFO {rt} refused: running without", file=sys.stderr)
    load0 = os.getloadavg()[0]
    cpu0 = resource.getrusage(resource.RUSAGE_SELF)
    try:
        result = fly_on_link(
            link,
            vehicle,
            _mission(seconds),
            make_controller(controller, vehicle),
            FlyOptions(output=output, rate_hz=rate, arm=True, echo=lambda _text: None),
        )
    finally:
        stop_simulator(sim)
        if realtime:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    cpu1 = resource.getrusage(resource.RUSAGE_SELF)
    c = result.columns
    hover = c["phase"] == Phase.TRAJECTORY
    fresh = hover & (c["trigger"] == 0)
    lat = c["latency_s"][fresh] * 1e3
    comp = c["compute_s"][fresh] * 1e3
    stamps = c["t_vehicle_s"][fresh]
    interval = np.diff(stamps) * 1e3
    cycles = len(c["phase"])
    skipped, late = _miss_causes(c, hover, 1.0 / rate)
    return {
        "exit_code": result.exit_code,
        "hover_cycles": int(fresh.sum()),
        "hover_s": float(stamps[-1] - stamps[0]) if stamps.size else float("nan"),
        "missed_deadlines": int((hover & (c["trigger"] == 1)).sum()),
        "missed_skipped": skipped,
        "missed_late": late,
        "latency_ms": _pct(lat),
        "compute_ms": _pct(comp),
        "state_interval_ms": _pct(interval),
        "state_age_ms": _pct(c["state_age_s"][fresh] * 1e3),
        "cpu_us_per_cycle": 1e6
        * ((cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime))
        / max(cycles, 1),
        "load_average": (load0, os.getloadavg()[0]),
        "pinned": pinned,
        "spin": spin,
        "realtime": realtime,
    }


def _miss_causes(c: dict, hover: np.ndarray, period_s: float) -> tuple[int, int]:
    """(skipped, late) watchdog cycles; see the module docstring."""
    trigger, t_v, t_m = c["trigger"], c["t_vehicle_s"], c["t_mono_s"]
    arrival = t_m + c["compute_s"] - c["latency_s"]
    skipped = late = 0
    for i in np.flatnonzero(hover & (trigger == 1)):
        j, k = i - 1, i + 1
        while j > 0 and trigger[j] == 1:
            j -= 1
        while k < len(trigger) - 1 and trigger[k] == 1:
            k += 1
        if t_v[k] - t_v[j] >= 1.5 * period_s:
            skipped += 1
        elif arrival[k] - t_m[j] > 1.5 * period_s:
            late += 1
    return skipped, late


def _pct(x: np.ndarray) -> dict:
    x = x[np.isfinite(x)]
    if not x.size:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    return {
        "p50": float(np.percentile(x, 50)),
        "p99": float(np.percentile(x, 99)),
        "max": float(x.max()),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=250.0)
    ap.add_argument("--output", default="attitude")
    ap.add_argument("--controller", default="motor_sta")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--no-pin", dest="pin", action="store_false", help="share the CPUs")
    ap.add_argument(
        "--no-spin", dest="spin", action="store_false", help="the simulator sleeps when pinned"
    )
    ap.add_argument("--rt", type=int, default=0, metavar="PRIO", help="SCHED_FIFO priority (1-99)")
    args = ap.parse_args()
    controller = args.controller
    spin = args.spin and args.pin and len(CPUS) >= 2
    runs = [
        run_once(args.seconds, args.rate, args.output, controller, args.pin, spin, args.rt)
        for _ in range(args.repeats)
    ]
    placement = "own CPUs" if all(r["pinned"] for r in runs) else "shared CPUs"
    placement += ", busy-waiting" if all(r["spin"] for r in runs) else ", sleeping"
    placement += f", SCHED_FIFO {args.rt}" if all(r["realtime"] for r in runs) else ""
    print(
        f"offboard loop: {args.rate:g} Hz, {args.output} output, controller {controller}, "
        f"mcopter-sim real time ({placement}), {args.seconds:g} s hover x {len(runs)}"
    )
    print("| run | cycles | latency p50 / p99 / max [ms] | compute p50 / p99 [ms] | missed "
          "deadlines: skipped / late / ours | state interval p50 / p99 / max [ms] | CPU [us/cycle] "
          "| load |")  # fmt: skip
    print("|---|---:|---|---|---:|---|---:|---|")
    for i, r in enumerate(runs, 1):
        lat, comp, itv = r["latency_ms"], r["compute_ms"], r["state_interval_ms"]
        ours = r["missed_deadlines"] - r["missed_skipped"] - r["missed_late"]
        print(
            f"| {i} | {r['hover_cycles']} | {lat['p50']:.3f} / {lat['p99']:.3f} / "
            f"{lat['max']:.2f} | {comp['p50']:.3f} / {comp['p99']:.3f} | "
            f"{r['missed_deadlines']}: {r['missed_skipped']} / {r['missed_late']} / "
            f"{ours} | {itv['p50']:.2f} / "
            f"{itv['p99']:.2f} / {itv['max']:.2f} | "
            f"{r['cpu_us_per_cycle']:.0f} | {r['load_average'][0]:.2f}-"
            f"{r['load_average'][1]:.2f} |"
        )
    p99 = statistics.median(r["latency_ms"]["p99"] for r in runs)
    missed = sum(r["missed_deadlines"] for r in runs)
    ours = missed - sum(r["missed_skipped"] + r["missed_late"] for r in runs)
    print(f"targets: p99 <= 2 ms: {'met' if p99 <= 2.0 else 'NOT met'} ({p99:.3f} ms); "
          f"zero missed deadlines: {'met' if missed == 0 else 'NOT met'} ({missed}, of which "
          f"{ours} with the state in time)")  # fmt: skip
    return 0 if all(r["exit_code"] == 0 for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
