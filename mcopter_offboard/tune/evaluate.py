"""Evaluating a batch of trials: M vehicle files (one per trial) x the same K draws.

An :data:`Evaluator` takes the M vehicle files of a batch and returns, per file, the
metrics of its K draws (name -> (K,) array, the fields of
:class:`~mcopter_offboard.metrics.Metrics`). Every trial flies the same K draws (common
random numbers: trials differ only by their gains): with a SPREAD file its draws
``first`` .. ``first + K - 1`` (seeds and plant / sensor perturbations), without one the
nominal scenario on seeds ``first`` .. ``first + K - 1``. The M x K flights are one batch
of :func:`mcopter_offboard.fleet.fly_fleet`; a member that crashed or diverged (the law
went non-finite or the error passed 1 m) counts as ``crashed``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np

from ..config import ScenarioConfig, VehicleFile
from ..fleet import Draw, Spread, fly_fleet
from ..metrics import Metrics

#: M vehicle files -> per file, metric name -> (K,) values.
Evaluator = Callable[[Sequence[VehicleFile]], list[dict[str, np.ndarray]]]


def trial_draws(runs: int, first: int, spread: Spread | None) -> tuple[Draw, ...]:
    """The K draws every trial flies (see the module docstring)."""
    if spread is None:
        return tuple(Draw.nominal_draws(runs, seed=first))
    return tuple(spread.draws(runs, first=first))


@dataclass(frozen=True)
class FleetEvaluator:
    """Flies the M x K members of a batch at once (member m K + k: trial m, draw k)."""

    scenario: ScenarioConfig
    controller: str
    draws: tuple[Draw, ...]

    def __call__(self, vehicles: Sequence[VehicleFile]) -> list[dict[str, np.ndarray]]:
        k = len(self.draws)
        files = [vf for vf in vehicles for _ in range(k)]
        draws = list(self.draws) * len(vehicles)
        rate = self.scenario.controller_rate_hz  # as simulate and montecarlo
        results = fly_fleet(self.controller, files, self.scenario, draws, rate_hz=rate)
        out = []
        for m in range(len(vehicles)):
            runs = results[m * k : (m + 1) * k]
            metrics = {
                f.name: np.array([getattr(r.metrics, f.name) for r in runs])
                for f in fields(Metrics)
            }
            metrics["crashed"] = np.array([r.failed for r in runs])
            out.append(metrics)
        return out
