"""Tracking metrics of one closed-loop flight (issue 5), from a :class:`~.harness.FlightLog`.

All errors use the true position and attitude of the plant (not the measurements), sampled at
the controller instants. Windows: the position RMSE and the yaw RMSE over t >= 2 s (after
the start transient); the maximum error and the recovery over t >= 10 s (the paper's
parameter change). The recovery time is measured from t = 10 s to the first instant after
which the position error stays below 1 cm to the end of the flight: 0 if it never leaves
1 cm, ``inf`` (JSON ``null`` with ``recovered: false``) if it is still above 1 cm at the end.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import frames

if TYPE_CHECKING:
    from .harness import FlightLog

#: Start of the RMSE windows [s].
SETTLE_S = 2.0
#: Start of the perturbation window (the paper's +30 % mass and inertia) [s].
PERTURBATION_S = 10.0
#: Position error below which the vehicle counts as recovered [m].
RECOVERY_BAND_M = 0.01


@dataclass(frozen=True, slots=True)
class Metrics:
    """The figures of one flight; units in the names. NaN = empty window (flight too short)."""

    rmse_position_m: float
    max_error_after_perturbation_m: float
    recovery_time_s: float
    recovered: bool
    rmse_yaw_rad: float
    mean_offset_m: float
    max_rotor_speed_rad_s: float
    saturation_fraction: float
    control_total_variation: float
    crashed: bool

    def to_json_dict(self) -> dict[str, float | bool | None]:
        """Plain JSON values: every non-finite number becomes ``None`` (JSON null)."""
        out: dict[str, float | bool | None] = {}
        for key, value in asdict(self).items():
            if isinstance(value, bool):
                out[key] = value
            else:
                out[key] = float(value) if math.isfinite(value) else None
        return out


def json_safe(value: object) -> object:
    """``value`` with every non-finite float, at any depth of dicts and lists, as None: what
    ``json.dumps(..., allow_nan=False)`` accepts (a bare NaN is not JSON)."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def position_error_m(log: FlightLog) -> np.ndarray:
    """|p_true - p_ref| at each controller instant, shape (N,) [m]."""
    return np.linalg.norm(log.true_p_enu - log.ref_p_enu, axis=1)


def yaw_from_quaternion(q: np.ndarray) -> np.ndarray:
    """ENU heading (rotation about z of the ZYX Euler angles) of (..., 4) quaternions [rad]."""
    return frames.yaw_enu(np.moveaxis(np.asarray(q, dtype=float), -1, 0))


def wrap_angle(angle_rad: np.ndarray) -> np.ndarray:
    """Wrap to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


def recovery_time_s(t_s: np.ndarray, error_m: np.ndarray, start_s: float, band_m: float) -> float:
    """Time from ``start_s`` until ``error_m`` stays below ``band_m`` to the end [s].

    0 if it is below the band over the whole window, ``inf`` if the last sample is not,
    NaN if the window is empty.
    """
    window = t_s >= start_s
    t, e = t_s[window], error_m[window]
    if t.size == 0:
        return math.nan
    outside = np.flatnonzero(e >= band_m)
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last == t.size - 1:
        return math.inf
    return float(t[last + 1] - start_s)


def total_variation(commands: np.ndarray) -> float:
    """sum_k sum_i |u_i(k+1) - u_i(k)| of a (N, n) command series (units of the commands)."""
    if commands.shape[0] < 2:
        return 0.0
    return float(np.abs(np.diff(commands, axis=0)).sum())


def _mean_offset(log: FlightLog, window: np.ndarray) -> float:
    if not window.any():
        return math.nan
    return float(np.linalg.norm(np.mean(log.true_p_enu[window] - log.ref_p_enu[window], axis=0)))


def compute_metrics(log: FlightLog) -> Metrics:
    """The issue's metrics of one flight (see the module docstring for the windows).

    ``mean_offset_m`` is |mean(p_true - p_ref)| over t >= 2 s, the steady offset (bias) a
    constant wind leaves; ``control_total_variation`` is the total variation of the
    commanded rotor speeds over the whole flight, summed over the rotors [rad/s];
    ``max_rotor_speed_rad_s`` the largest commanded rotor speed; ``saturation_fraction`` the
    share of controller steps whose allocation clipped.
    """
    t = log.t_s
    err = position_error_m(log)
    settled = t >= SETTLE_S
    after = t >= PERTURBATION_S
    yaw_err = wrap_angle(yaw_from_quaternion(log.true_q_enu_flu) - log.ref_yaw_rad)
    recovery = recovery_time_s(t, err, PERTURBATION_S, RECOVERY_BAND_M)
    return Metrics(
        rmse_position_m=_rms(err[settled]),
        max_error_after_perturbation_m=float(err[after].max()) if after.any() else math.nan,
        recovery_time_s=recovery,
        recovered=math.isfinite(recovery),
        rmse_yaw_rad=_rms(yaw_err[settled]),
        mean_offset_m=_mean_offset(log, settled),
        max_rotor_speed_rad_s=float(np.max(log.cmd_rotor_speeds_rad_s)),
        saturation_fraction=float(np.mean(log.saturated)),
        control_total_variation=total_variation(log.cmd_rotor_speeds_rad_s),
        crashed=bool(log.crashed),
    )
