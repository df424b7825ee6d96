"""The floor the sensing puts under the true position error, per sensing scenario.

    .venv/bin/python bench/sensing_floor.py [--runs 20] [--scenarios a,b,...]

A loop that tracked the measured position perfectly within its bandwidth w would have as
its true error the position sensor's error (white + Gauss-Markov + per-flight bias,
``mcopter_sim.sensors``) low-passed at w (first order). This feeds the scenario's position sensor
a constant truth for seeds 0 .. runs - 1 at the physics rate and prints, per w, the median
RMSE over t >= 2 s and the median and p95 of the largest error over t >= 10 s (the
windows of :mod:`mcopter_offboard.metrics`) [mm]: no controller that is given this
position can do better in the mean (docs/derivation.md, "The law on real sensing").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mcopter_offboard.config import load_scenario
from mcopter_offboard.fleet.summary import percentile
from mcopter_offboard.metrics import PERTURBATION_S
from mcopter_sim.sensors import BatchSensorModel

SCENARIOS = ("sensing_mild", "sensing_moderate", "sensing_severe")
BANDWIDTHS_RAD_S = (2.0, 5.0, np.inf)
#: Start of the RMSE window [s] (as metrics.py).
RMSE_FROM_S = 2.0


def position_errors(scenario: str, runs: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t_s, e)``: the held position-sensor error ``e`` (T, runs, 3) [m] at the physics
    instants ``t_s`` (T,) [s] of seeds 0 .. runs - 1 (zero before the first sample)."""
    sc = load_scenario(f"configs/scenarios/{scenario}.yaml")
    sensors = BatchSensorModel(sc.sensors, list(range(runs)), kinds=("position",))
    zero = np.zeros((runs, 3))
    t_s = np.arange(0.0, sc.duration_s, 1.0 / sc.physics_rate_hz)
    held = np.zeros((runs, 3))
    out = np.empty((t_s.size, runs, 3))
    for i, t in enumerate(t_s):
        for m in sensors.poll(float(t), lambda kind: (zero, zero)):
            held[m.members] = m.a[m.members]
        out[i] = held
    return t_s, out


def low_pass(t_s: np.ndarray, e: np.ndarray, w_rad_s: float) -> np.ndarray:
    """First-order low-pass of ``e`` along axis 0 at ``w_rad_s`` (inf: ``e`` itself)."""
    if not np.isfinite(w_rad_s):
        return e
    k = 1.0 - np.exp(-w_rad_s * (t_s[1] - t_s[0]))
    y, out = np.zeros_like(e[0]), np.empty_like(e)
    for i in range(e.shape[0]):
        y = y + k * (e[i] - y)
        out[i] = y
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=20, help="seeds per scenario")
    p.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma list")
    args = p.parse_args(argv)
    for scenario in args.scenarios.split(","):
        t_s, e = position_errors(scenario, args.runs)
        for w in BANDWIDTHS_RAD_S:
            n = np.linalg.norm(low_pass(t_s, e, w), axis=2)
            rmse = 1e3 * np.sqrt(np.mean(n[t_s >= RMSE_FROM_S] ** 2, axis=0))
            worst = 1e3 * n[t_s >= PERTURBATION_S].max(axis=0)
            print(
                f"{scenario}, low-pass {w:g} rad/s: RMSE median {percentile(rmse, 50):.1f} mm; "
                f"max after {PERTURBATION_S:g} s median {percentile(worst, 50):.1f}, "
                f"p95 {percentile(worst, 95):.1f} mm"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
