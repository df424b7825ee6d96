"""Speed of one controller step: state in, setpoint out, trajectory reference included;
and of the batched step of N vehicles at once.

    .venv/bin/python bench/controller.py [--controllers se3,pid] [--steps 2500] [--repeat 5]
                                         [--vehicle configs/paper_quad.yaml]
                                         [--batch 1,10,100,1000] [--batch-steps 500]
                                         [--batch-controllers motor_sta,se3,pid]
                                         [--write docs/benchmarks.md]

``--vehicle``: the vehicle file whose gains the controllers take (default the paper's;
``configs/paper_quad_sensing.yaml`` times the law with its sensing switches). For each
controller the states come from its own closed-loop flight of the paper scenario
(``configs/scenarios/paper_square.yaml``, the first ``--steps`` controller instants, so the
states and the law's internal state are realistic); the timed call is
``ctrl.update(state, trajectory.reference(t))`` for that sequence, replayed ``--repeat``
times after a reset. Figures: median and 90th percentile of the per-call times [us] (each
call timed with ``--clock``: ``process`` (default) the CPU time of this process, which a
loaded machine's other processes do not inflate, or ``wall``).

Batched: ``make_batch_controller(name, [vehicle file] * N)`` stepped through the first
``--batch-steps`` of those states, each member's position but the first offset by its own
fixed 1 cm draw (so the members differ; N = 1 replays the single controller's states);
figure: the median per-call time divided by N [us per vehicle-step] (the reference is
computed once per call, as a fleet does). ``--write`` replaces the ``## Controller``
section of the given markdown file (the rest is left as it is).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sections import write_section  # bench/sections.py, beside this script

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.control.interface import BatchVehicleState, VehicleState
from mcopter_offboard.control.registry import (
    controller_names,
    make_batch_controller,
    make_controller,
)
from mcopter_offboard.harness import run_closed_loop
from mcopter_offboard.trajectory import make_trajectory

TARGET_US = 100.0
VEHICLE = "configs/paper_quad.yaml"
SCENARIO = "configs/scenarios/paper_square.yaml"
SECTION = "## Controller"


def recorded_states(name: str, steps: int) -> list[VehicleState]:
    """The measured states of ``name``'s own flight of the paper scenario (first ``steps``)."""
    vf = load_vehicle_file(VEHICLE)
    sc = load_scenario(SCENARIO)
    sc = sc.model_copy(update={"duration_s": steps / sc.controller_rate_hz})
    log = run_closed_loop(vf, sc, make_controller(name, vf))
    return [
        VehicleState(
            float(t), log.meas_p_enu[k], log.meas_v_enu[k], log.meas_q_enu_flu[k], log.meas_w_flu[k]
        )
        for k, t in enumerate(log.t_s)
    ]


#: ``--clock``: CPU time of this process (robust to the other processes on a loaded
#: machine: a preempted call is not charged their time) or the wall clock.
CLOCKS = {"process": time.process_time_ns, "wall": time.perf_counter_ns}
CLOCK = CLOCKS["process"]


def time_steps(name: str, states: list[VehicleState], repeat: int) -> np.ndarray:
    """Per-call times [us] of update(state, reference(t)) over ``repeat`` replays."""
    vf = load_vehicle_file(VEHICLE)
    trajectory = make_trajectory(load_scenario(SCENARIO).trajectory)
    ctrl = make_controller(name, vf)
    clock = CLOCK
    out = []
    for _ in range(repeat):
        ctrl.reset()
        for state in states:
            t0 = clock()
            ctrl.update(state, trajectory.reference(state.t_s))
            out.append(clock() - t0)
    return np.array(out) / 1000.0


def batch_cost(name: str, states: list[VehicleState], n: int, steps: int) -> float:
    """Median time of one batched step of ``n`` members divided by n [us per vehicle-step]."""
    vf = load_vehicle_file(VEHICLE)
    trajectory = make_trajectory(load_scenario(SCENARIO).trajectory)
    offsets = 0.01 * np.random.default_rng(0).standard_normal((n, 3))
    offsets[0] = 0.0  # member 0 flies the single controller's states: N = 1 compares
    batch = [
        BatchVehicleState(
            s.t_s,
            s.p_enu + offsets,
            np.tile(s.v_enu, (n, 1)),
            np.tile(s.q_enu_flu, (n, 1)),
            np.tile(s.w_flu, (n, 1)),
        )
        for s in states[:steps]
    ]
    ctrl = make_batch_controller(name, [vf] * n)
    clock = CLOCK
    out = []
    for state in batch:
        t0 = clock()
        ctrl.update(state, trajectory.reference(state.t_s))
        out.append(clock() - t0)
    return float(statistics.median(out)) / 1000.0 / n


def report(
    rows: list[tuple[str, float, float]],
    batch_rows: list[tuple[str, list[float]]],
    sizes: list[int],
    steps: int,
    repeat: int,
    batch_steps: int,
    clock: str,
) -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = [
        SECTION,
        "",
        "One controller step in CPython (state in, setpoint out, trajectory reference",
        f"included), gains of {VEHICLE}: {steps} states of each controller's own",
        "paper_square flight replayed",
        f"{repeat} times; median and 90th percentile per call ({clock} clock: "
        + ("the CPU time of this process)." if clock == "process" else "wall time)."),
        f"Target for motor_sta: <= {TARGET_US:g} us median (RotorPy's SE(3) controller +",
        "trajectory: ~190 us here).",
        "",
        "    .venv/bin/python bench/controller.py --write docs/benchmarks.md",
        "",
        "| controller | median [us] | p90 [us] |",
        "|---|---:|---:|",
    ]
    lines += [f"| {name} | {med:.1f} | {p90:.1f} |" for name, med, p90 in rows]
    if batch_rows:
        lines += [
            "",
            f"Batched (``make_batch_controller``, N members stepped at once, {batch_steps} of",
            "the same states, each member's position but the first offset by its own 1 cm",
            "draw): median time of one batched step / N [us per vehicle-step]; N = 1 runs",
            "the float law on the single controller's states.",
            "",
            "| controller | " + " | ".join(f"N = {n}" for n in sizes) + " |",
            "|---|" + "---:|" * len(sizes),
        ]
        lines += [
            f"| {name} | " + " | ".join(f"{c:.2f}" for c in costs) + " |"
            for name, costs in batch_rows
        ]
    lines += [
        "",
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"1-min load average {load:.2f} when measured" + (" (loaded)." if load > 1.0 else "."),
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    global CLOCK, VEHICLE
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controllers", default=",".join(controller_names()), help="comma list")
    p.add_argument("--steps", type=int, default=2500, help="states per replay")
    p.add_argument("--repeat", type=int, default=5, help="replays per controller")
    p.add_argument("--clock", choices=sorted(CLOCKS), default="process", help="timer per call")
    p.add_argument("--vehicle", default=VEHICLE, help="vehicle file (gains)")
    p.add_argument("--batch", default="1,10,100,1000", help="batch sizes N ('' for none)")
    p.add_argument("--batch-steps", type=int, default=500, help="batched steps per N")
    p.add_argument("--batch-controllers", default="motor_sta,se3,pid", help="comma list")
    p.add_argument(
        "--write", type=Path, help="markdown file whose ## Controller section to replace"
    )
    args = p.parse_args(argv)
    CLOCK = CLOCKS[args.clock]
    VEHICLE = args.vehicle
    rows = []
    states: dict[str, list[VehicleState]] = {}
    for name in args.controllers.split(","):
        states[name] = recorded_states(name, args.steps)
        times = time_steps(name, states[name], args.repeat)
        rows.append((name, float(statistics.median(times)), float(np.percentile(times, 90))))
        print(f"{name}: median {rows[-1][1]:.1f} us, p90 {rows[-1][2]:.1f} us", file=sys.stderr)
    sizes = [int(n) for n in args.batch.split(",") if n]
    batch_rows = []
    for name in args.batch_controllers.split(",") if sizes else []:
        seq = states.get(name) or recorded_states(name, max(args.steps, args.batch_steps))
        costs = [batch_cost(name, seq, n, args.batch_steps) for n in sizes]
        batch_rows.append((name, costs))
        shown = ", ".join(f"N={n} {c:.2f} us" for n, c in zip(sizes, costs, strict=True))
        print(f"{name} batched: {shown}", file=sys.stderr)
    text = report(rows, batch_rows, sizes, args.steps, args.repeat, args.batch_steps, args.clock)
    print(text)
    if args.write:
        write_section(args.write, SECTION, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
