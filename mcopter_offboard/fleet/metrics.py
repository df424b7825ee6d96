"""The flight metrics of :mod:`mcopter_offboard.metrics`, accumulated for N members at once.

The same windows and definitions as :func:`~mcopter_offboard.metrics.compute_metrics`
(RMSEs over t >= SETTLE_S, the maximum error and the recovery over t >= PERTURBATION_S, total
variation of the commands over the whole flight, ...), taken one controller instant at a
time so that a fleet keeps O(N) memory instead of its time series. Member k equals
``compute_metrics`` of the single flight to round-off (the sums are taken in another
order; tests/test_fleet.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import (
    PERTURBATION_S,
    RECOVERY_BAND_M,
    SETTLE_S,
    Metrics,
    wrap_angle,
    yaw_from_quaternion,
)

#: A member whose position error exceeds this at some t >= SETTLE_S counts as diverged [m].
DIVERGED_M = 1.0


class FleetMetrics:
    """Running sums of N members, fed at every controller instant by :meth:`add`."""

    def __init__(self, n: int) -> None:
        self.n = n
        self._settled = 0
        self._after = 0
        self._samples = 0
        self._sq = np.zeros(n)
        self._sq_yaw = np.zeros(n)
        self._offset = np.zeros((n, 3))
        self._max_after = np.full(n, -math.inf)
        self._max_settled = np.full(n, -math.inf)
        self._max_rotor = np.full(n, -math.inf)
        self._saturated = np.zeros(n)
        self._tv = np.zeros(n)
        self._prev_cmd: np.ndarray | None = None
        self._last_t = math.nan
        self._t_after: list[float] = []
        self._last_out = np.full(n, -1)
        self._nonfinite = np.zeros(n, dtype=bool)

    def add(
        self,
        t_s: float,
        p_enu: np.ndarray,
        q_enu_flu: np.ndarray,
        ref_p_enu: np.ndarray,
        ref_yaw_rad: float,
        cmd_rad_s: np.ndarray,
        saturated: np.ndarray,
    ) -> None:
        """One controller instant: true positions (N, 3) [m] and attitudes (N, 4), the
        reference, the rotor commands issued (N, n) [rad/s] and the saturation flags (N,)."""
        d = p_enu - ref_p_enu
        err = np.sqrt(np.einsum("ij,ij->i", d, d))
        self._nonfinite |= ~np.isfinite(err)
        self._samples += 1
        self._saturated += saturated
        self._max_rotor = np.maximum(self._max_rotor, cmd_rad_s.max(axis=1))
        if self._prev_cmd is not None:
            self._tv += np.abs(cmd_rad_s - self._prev_cmd).sum(axis=1)
        self._prev_cmd = cmd_rad_s.copy()
        if t_s >= SETTLE_S:
            self._settled += 1
            self._sq += err * err
            yaw = wrap_angle(yaw_from_quaternion(q_enu_flu) - ref_yaw_rad)
            self._sq_yaw += yaw * yaw
            self._offset += d
            self._max_settled = np.maximum(self._max_settled, err)
        if t_s >= PERTURBATION_S:
            self._t_after.append(t_s)
            self._max_after = np.maximum(self._max_after, err)
            self._last_out[err >= RECOVERY_BAND_M] = self._after
            self._after += 1

    def _recovery(self) -> np.ndarray:
        """Time from PERTURBATION_S until the error stays below the band [s] (see
        :func:`~mcopter_offboard.metrics.recovery_time_s`)."""
        if not self._after:
            return np.full(self.n, math.nan)
        t = np.asarray(self._t_after)
        last = self._last_out
        out = np.where(last < 0, 0.0, math.inf)
        ok = (last >= 0) & (last < self._after - 1)
        out[ok] = t[last[ok] + 1] - PERTURBATION_S
        return out

    def diverged(self) -> np.ndarray:
        """(N,) bool: a non-finite error or one above :data:`DIVERGED_M` after SETTLE_S."""
        return self._nonfinite | (self._max_settled > DIVERGED_M)

    def finish(self, crashed: np.ndarray) -> list[Metrics]:
        """The :class:`~mcopter_offboard.metrics.Metrics` of every member."""
        nan = np.full(self.n, math.nan)
        rmse = np.sqrt(self._sq / self._settled) if self._settled else nan
        rmse_yaw = np.sqrt(self._sq_yaw / self._settled) if self._settled else nan
        offset = (
            np.sqrt(np.sum((self._offset / self._settled) ** 2, axis=1)) if self._settled else nan
        )
        max_after = self._max_after if self._after else nan
        recovery = self._recovery()
        sat = self._saturated / self._samples
        return [
            Metrics(
                rmse_position_m=float(rmse[k]),
                max_error_after_perturbation_m=float(max_after[k]),
                recovery_time_s=float(recovery[k]),
                recovered=bool(math.isfinite(recovery[k])),
                rmse_yaw_rad=float(rmse_yaw[k]),
                mean_offset_m=float(offset[k]),
                max_rotor_speed_rad_s=float(self._max_rotor[k]),
                saturation_fraction=float(sat[k]),
                control_total_variation=float(self._tv[k]),
                crashed=bool(crashed[k]),
            )
            for k in range(self.n)
        ]
