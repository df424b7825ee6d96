"""Plant simulator speed: simulated seconds per wall second at 1 kHz, single and batched.

    .venv/bin/python bench/sim.py [--repeats 5] [--n 1000]

Each figure is the median over ``--repeats`` runs (the machine is shared). Single vehicle:
20 s of flight (20,000 RK4 steps) per run, holding a hover command. Batched: 1 s of flight
(1,000 steps) of N vehicles per run. Scenarios: ``paper_square`` (ideal motors, aero
acceleration profile, parameter event), ``paper_square_realistic`` (+ 30 ms motor lag) and
``figure_eight_wind`` (+ body drag, 2 m/s wind, Dryden turbulence).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from mcopter_sim import BatchPlant, Plant

from mcopter_offboard.config import load_scenario, load_vehicle_file

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("paper_square", "paper_square_realistic", "figure_eight_wind")


def _median_time(make, repeats: int) -> float:
    """Median wall time of ``make()()`` over repeats; building the plant is not timed."""
    times = []
    for _ in range(repeats):
        run = make()
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_single(vehicle, scenario, repeats: int, flight_s: float = 20.0) -> float:
    """RK4 steps per wall second, one vehicle."""
    cmd = [vehicle.omega_hover_rad_s] * vehicle.n_rotors

    def make():
        plant = Plant(vehicle, scenario)
        return lambda: plant.advance(flight_s, cmd)

    steps = round(flight_s * scenario.physics_rate_hz)
    return steps / _median_time(make, repeats)


def bench_batch(vehicle, scenario, n: int, repeats: int, flight_s: float = 1.0) -> float:
    """Vehicle-steps per wall second, N vehicles."""
    rng = np.random.default_rng(0)
    cmd = vehicle.omega_hover_rad_s + rng.normal(0.0, 2.0, (n, vehicle.n_rotors))

    def make():
        plant = BatchPlant(vehicle, scenario, n=n)
        return lambda: plant.advance(flight_s, cmd)

    steps = round(flight_s * scenario.physics_rate_hz)
    return n * steps / _median_time(make, repeats)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per figure (median)")
    parser.add_argument("--n", type=int, default=1000, help="batch size")
    args = parser.parse_args(argv)
    vehicle = load_vehicle_file(ROOT / "configs/paper_quad.yaml").vehicle
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"median of {args.repeats} runs; physics 1 kHz; batch N = {args.n}\n")
    print(
        "| scenario | single: RK4 steps/s | single: sim s / wall s "
        "| batched: vehicle-steps/s | batched: sim s / wall s |"
    )
    print("|---|---:|---:|---:|---:|")
    for name in SCENARIOS:
        sc = load_scenario(ROOT / f"configs/scenarios/{name}.yaml")
        single = bench_single(vehicle, sc, args.repeats)
        batch = bench_batch(vehicle, sc, args.n, args.repeats)
        rate = sc.physics_rate_hz
        print(
            f"| {name} | {single:,.0f} | {single / rate:.1f} "
            f"| {batch:,.0f} | {batch / args.n / rate:.2f} |"
        )
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
