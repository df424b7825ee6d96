"""Evaluating a batch of trials: M vehicle files (one per trial) x the same K draws.

An :data:`Evaluator` takes the M vehicle files of a batch and returns, per file, the
metrics of its K draws (name -> (K,) array, the fields of
:class:`~mcopter_offboard.metrics.Metrics`). Every trial flies the same K draws (common
random numbers: trials differ only by their gains). Draw k is the scenario flown with seed
``seed + k`` (turbulence and sensor noise).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np

from ..config import ScenarioConfig, VehicleFile
from ..metrics import Metrics

#: M vehicle files -> per file, metric name -> (K,) values.
Evaluator = Callable[[Sequence[VehicleFile]], list[dict[str, np.ndarray]]]

#: The metrics of a draw whose controller faulted (refused a state): failed, no numbers.
FAULTED = Metrics(
    rmse_position_m=np.nan,
    max_error_after_perturbation_m=np.nan,
    recovery_time_s=np.nan,
    recovered=False,
    rmse_yaw_rad=np.nan,
    mean_offset_m=np.nan,
    max_rotor_speed_rad_s=np.nan,
    saturation_fraction=np.nan,
    control_total_variation=np.nan,
    crashed=True,
)


def stack(draws: Sequence[Metrics]) -> dict[str, np.ndarray]:
    """K per-draw metrics -> name -> (K,) array."""
    return {f.name: np.array([getattr(m, f.name) for m in draws]) for f in fields(Metrics)}


@dataclass(frozen=True)
class SerialEvaluator:
    """Flies every (trial, draw) one after the other with the single-flight harness."""

    scenario: ScenarioConfig
    controller: str
    runs_per_trial: int
    seed: int = 0

    def __call__(self, vehicles: Sequence[VehicleFile]) -> list[dict[str, np.ndarray]]:
        from ..control.registry import make_controller
        from ..harness import run_closed_loop
        from ..metrics import compute_metrics

        rate = self.scenario.controller_rate_hz
        out = []
        for vf in vehicles:
            draws = []
            for k in range(self.runs_per_trial):
                ctrl = make_controller(self.controller, vf, rate)
                try:
                    log = run_closed_loop(vf, self.scenario, ctrl, seed=self.seed + k)
                except ValueError:  # the controller refused a state: a fault of these gains
                    draws.append(FAULTED)
                    continue
                draws.append(compute_metrics(log))
            out.append(stack(draws))
        return out
