"""The cost ``tune`` minimises: one number over the K draws of a trial [mm].

Per draw k the metrics of :mod:`mcopter_offboard.metrics` (true position error, windows
there): RMSE_k over t >= 2 s, E_k the largest error after the perturbation (t >= 10 s),
S_k the share of saturated controller steps, TV_k the total variation of the commanded
rotor speeds [rad/s]. A draw *fails* when the vehicle crashed or a metric is not finite (a
controller fault); its RMSE_k and E_k then count as at least 1 m, its S_k as 1 and its
TV_k as 0. Over the K draws::

    cost = p95(RMSE) + w_E p95(E) + w_S mean(S) + w_TV mean(TV / (T n)) + w_C (failed / K)

in millimetres, with T the flight's duration [s] and n the rotor count (TV / (T n) is the
mean rotor-command slew [rad/s^2]). p95 is numpy's linear-interpolated 95th percentile
(with K = 4 it lies between the two worst draws). A scenario shorter than 10 s has no E
term. The default weights (:class:`CostWeights`; a SPACE file's ``cost:`` overrides them):
w_E = 0.5, w_S = 20 mm per unit saturated share, w_TV = 0.2 mm per 1000 rad/s^2 of slew
(sensor noise makes a stiff law's commands chatter: ~ 5000 rad/s^2 for motor_sta on
paper_square_realistic, ~ 2600 for se3_realistic, so ~ 1 mm), w_C = 1000 mm per failed
draw share.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from ..config.types import Frozen
from ..metrics import PERTURBATION_S

#: The error metrics of a failed draw count as at least this much [m].
FAILED_ERROR_M = 1.0


class CostWeights(Frozen):
    """Weights of the cost terms (see the module docstring)."""

    max_error_weight: float = Field(
        default=0.5, ge=0.0, le=100.0, description="w_E, per mm of p95 max error after 10 s"
    )
    saturation_weight_mm: float = Field(
        default=20.0, ge=0.0, le=1e6, description="w_S [mm] per unit mean saturated share"
    )
    slew_weight_mm_per_rad_s2: float = Field(
        default=2e-4, ge=0.0, le=1.0, description="w_TV [mm / (rad/s^2)] of mean rotor slew"
    )
    crash_penalty_mm: float = Field(
        default=1000.0, ge=0.0, le=1e9, description="w_C [mm] per unit failed-draw share"
    )


@dataclass(frozen=True)
class TrialCost:
    """The cost [mm] and its terms (JSON-ready floats), over K draws."""

    cost_mm: float
    p95_rmse_mm: float
    p95_max_error_mm: float
    mean_saturation: float
    mean_slew_rad_s2: float
    failed: int
    draws: int

    def terms(self) -> dict[str, float]:
        return {
            "cost_mm": self.cost_mm,
            "p95_rmse_mm": self.p95_rmse_mm,
            "p95_max_error_mm": self.p95_max_error_mm,
            "mean_saturation": self.mean_saturation,
            "mean_slew_rad_s2": self.mean_slew_rad_s2,
            "failed": float(self.failed),
            "draws": float(self.draws),
        }


def trial_cost(
    metrics: Mapping[str, np.ndarray], duration_s: float, n_rotors: int, weights: CostWeights
) -> TrialCost:
    """The cost of one trial from its K draws' metrics (name -> (K,) array, the field names
    of :class:`~mcopter_offboard.metrics.Metrics`)."""
    rmse = np.asarray(metrics["rmse_position_m"], dtype=float)
    emax = np.asarray(metrics["max_error_after_perturbation_m"], dtype=float)
    sat = np.asarray(metrics["saturation_fraction"], dtype=float)
    tv = np.asarray(metrics["control_total_variation"], dtype=float)
    crashed = np.asarray(metrics["crashed"], dtype=bool)
    has_window = duration_s > PERTURBATION_S
    failed = crashed | ~np.isfinite(rmse) | ~np.isfinite(sat) | ~np.isfinite(tv)
    if has_window:
        failed |= ~np.isfinite(emax)
    ok = ~failed
    rmse = np.where(ok, rmse, np.fmax(rmse, FAILED_ERROR_M))
    emax = np.where(ok, emax, np.fmax(emax, FAILED_ERROR_M)) if has_window else np.zeros_like(rmse)
    slew = np.where(ok, tv / (duration_s * n_rotors), 0.0)
    p95_rmse = 1000.0 * float(np.percentile(rmse, 95))
    p95_emax = 1000.0 * float(np.percentile(emax, 95))
    mean_sat = float(np.mean(np.where(ok, sat, 1.0)))
    mean_slew = float(np.mean(slew))
    n_failed = int(failed.sum())
    cost = (
        p95_rmse
        + weights.max_error_weight * p95_emax
        + weights.saturation_weight_mm * mean_sat
        + weights.slew_weight_mm_per_rad_s2 * mean_slew
        + weights.crash_penalty_mm * n_failed / rmse.size
    )
    return TrialCost(cost, p95_rmse, p95_emax, mean_sat, mean_slew, n_failed, int(rmse.size))
