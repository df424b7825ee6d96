"""Plant simulator speed: simulated seconds per wall second at 1 kHz, single and batched.

    .venv/bin/python bench/sim.py [--repeats 5] [--n 1000]

Each figure is the median over ``--repeats`` runs, by the wall clock and (in brackets) by
the process's CPU time: the machine is shared, and the CPU figure is what the simulator
itself costs. Single vehicle: 20 s of flight (20,000 RK4 steps) per run, holding a hover
command. Batched: 1 s of flight (1,000 steps) of N vehicles per run. Building the plant is
not timed. Scenarios: ``paper_square`` (ideal motors, aero acceleration profile, parameter
event), ``paper_square_realistic`` (+ 30 ms motor lag) and ``figure_eight_wind`` (+ body
drag, 2 m/s wind, Dryden turbulence).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mcopter_offboard.config import ScenarioConfig, VehicleConfig, load_scenario, load_vehicle_file
from mcopter_sim import BatchPlant, Plant

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("paper_square", "paper_square_realistic", "figure_eight_wind")


def _median_times(make: Callable[[], Callable[[], object]], repeats: int) -> tuple[float, float]:
    """Median wall and CPU (process) time of ``make()()``; building the plant is not timed.

    The CPU time is what the simulator itself costs; the wall time also counts the waits
    when other work shares the cores.
    """
    wall, cpu = [], []
    for _ in range(repeats):
        run = make()
        t0, c0 = time.perf_counter(), time.process_time()
        run()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def bench_single(
    vehicle: VehicleConfig, scenario: ScenarioConfig, repeats: int, flight_s: float = 20.0
) -> tuple[float, float]:
    """RK4 steps per second (wall, CPU), one vehicle."""
    cmd = [vehicle.omega_hover_rad_s] * vehicle.n_rotors

    def make() -> Callable[[], None]:
        plant = Plant(vehicle, scenario)
        return lambda: plant.advance(flight_s, cmd)

    steps = round(flight_s * scenario.physics_rate_hz)
    wall, cpu = _median_times(make, repeats)
    return steps / wall, steps / cpu


def bench_batch(
    vehicle: VehicleConfig, scenario: ScenarioConfig, n: int, repeats: int, flight_s: float = 1.0
) -> tuple[float, float]:
    """Vehicle-steps per second (wall, CPU), N vehicles."""
    rng = np.random.default_rng(0)
    cmd = vehicle.omega_hover_rad_s + rng.normal(0.0, 2.0, (n, vehicle.n_rotors))

    def make() -> Callable[[], None]:
        plant = BatchPlant(vehicle, scenario, n=n)
        return lambda: plant.advance(flight_s, cmd)

    steps = round(flight_s * scenario.physics_rate_hz)
    wall, cpu = _median_times(make, repeats)
    return n * steps / wall, n * steps / cpu


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per figure (median)")
    parser.add_argument("--n", type=int, default=1000, help="batch size")
    args = parser.parse_args(argv)
    vehicle = load_vehicle_file(ROOT / "configs/paper_quad.yaml").vehicle
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"median of {args.repeats} runs; physics 1 kHz; batch N = {args.n}\n")
    print(
        "| scenario | single: RK4 steps/s, wall (CPU) | single: sim s / wall s "
        "| batched: vehicle-steps/s, wall (CPU) | batched: sim s / wall s |"
    )
    print("|---|---:|---:|---:|---:|")
    for name in SCENARIOS:
        sc = load_scenario(ROOT / f"configs/scenarios/{name}.yaml")
        single, single_cpu = bench_single(vehicle, sc, args.repeats)
        batch, batch_cpu = bench_batch(vehicle, sc, args.n, args.repeats)
        rate = sc.physics_rate_hz
        print(
            f"| {name} | {single:,.0f} ({single_cpu:,.0f}) | {single / rate:.1f} "
            f"| {batch:,.0f} ({batch_cpu:,.0f}) | {batch / args.n / rate:.2f} |"
        )
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
