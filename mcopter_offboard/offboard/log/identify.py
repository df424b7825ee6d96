"""The autopilot's attitude response, identified from a flight log of ``fly``.

An autopilot that closes its own attitude loop follows the tilt we command with a lag; the
outer loop is designed for it (docs/firmware.md) and its acceleration feed-forward is taken
that far ahead (``autopilot.attitude_time_constant_s`` of the vehicle file). The model, per
tilt axis (roll and pitch, rad), is a dead time ``d`` then a first-order lag ``tau``:

    tau y'(t) + y(t) = u(t - d)

with ``u`` the commanded tilt (the attitude sent, ``out_q_enu_flu``; for the rates output,
which sends no attitude, the law's desired attitude ``cmd_q_enu_flu_d``) and ``y`` the
measured tilt (``q_enu_flu``), both resampled on a uniform grid of ``dt``. :func:`fit_lag`
searches ``(tau, d)`` on a grid by least squares on both axes at once, the simulated
response started from the measured value; the effective lag is ``tau + d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import frames
from ..phase import Phase

#: the grid searched [s]
TAUS_S = np.arange(0.0, 0.8001, 0.01)
DELAYS_S = np.arange(0.0, 0.2001, 0.004)
#: resampling step [s]
DT_S = 0.004
#: fewer samples than this in the airborne window: nothing to identify
MIN_SAMPLES = 250


@dataclass(frozen=True, slots=True)
class LagFit:
    """``tau_s`` lag time constant, ``delay_s`` dead time [s], ``r2`` share of the measured
    tilt's variance the model explains, ``samples`` on the uniform grid."""

    tau_s: float
    delay_s: float
    r2: float
    samples: int

    @property
    def effective_lag_s(self) -> float:
        return self.tau_s + self.delay_s


def tilt_xy(q_enu_flu: np.ndarray) -> np.ndarray:
    """Roll and pitch tilt of attitudes (N, 4) ``(w, x, y, z)`` as the world x, y components
    of the body z axis (N, 2) [rad for small tilts]: heading-free, what a tilt command moves."""
    zx, zy, _ = frames.body_z(q_enu_flu.T)
    return np.stack([zx, zy], axis=1)


def simulate_lag(
    u: np.ndarray, y0: np.ndarray, tau_s: float, delay_s: float, dt_s: float
) -> np.ndarray:
    """Response (N, k) of ``tau y' + y = u(t - d)`` to inputs (N, k) sampled at ``dt_s``,
    from ``y0`` (k,), the input held at ``u[0]`` before the start (zero-order hold)."""
    shift = round(delay_s / dt_s)
    u_d = np.vstack([np.repeat(u[:1], shift, axis=0), u[: len(u) - shift]]) if shift else u
    return _lag(u_d, y0, tau_s, dt_s)


def _lag(u: np.ndarray, y0: np.ndarray, tau_s: float, dt_s: float) -> np.ndarray:
    """``y[i] = a y[i-1] + (1 - a) u[i-1]``, ``a = exp(-dt / tau)``: the exact discrete lag."""
    if tau_s <= 0.0:
        return u.copy()
    a = float(np.exp(-dt_s / tau_s))
    out = np.empty_like(u)
    for k in range(u.shape[1]):
        col, prev, y = u[:, k].tolist(), float(y0[k]), [float(y0[k])]
        for value in col[:-1]:
            prev = a * prev + (1.0 - a) * value
            y.append(prev)
        out[:, k] = y
    return out


def fit_lag(t_s: np.ndarray, commanded: np.ndarray, measured: np.ndarray) -> LagFit:
    """Best ``(tau, d)`` on the grid for commanded / measured tilts (N, k) at times ``t_s``
    (increasing, any spacing); ``ValueError`` if too short or with no tilt motion.

    The lag does not depend on the delay: each ``tau`` filters the input once (held at its
    first value for the longest delay before the start), and each ``d`` is a shift of that.
    """
    grid = np.arange(t_s[0], t_s[-1], DT_S)
    if grid.size < MIN_SAMPLES:
        raise ValueError(f"{grid.size} samples of {DT_S * 1e3:g} ms: too short to identify")
    u = np.stack([np.interp(grid, t_s, commanded[:, i]) for i in range(commanded.shape[1])], 1)
    y = np.stack([np.interp(grid, t_s, measured[:, i]) for i in range(measured.shape[1])], 1)
    var = float(np.sum((y - y.mean(axis=0)) ** 2))
    if var < 1e-9:
        raise ValueError("the measured tilt does not move: nothing to identify")
    shifts = np.unique(np.round(DELAYS_S / DT_S).astype(int))
    pad = int(shifts.max())
    u_ext = np.vstack([np.repeat(u[:1], pad, axis=0), u])
    n = len(y)
    best = (np.inf, 0.0, 0.0)
    for tau in TAUS_S:
        z = _lag(u_ext, y[0], float(tau), DT_S)
        for s in shifts:
            sse = float(np.sum((z[pad - s : pad - s + n] - y) ** 2))
            if sse < best[0]:
                best = (sse, float(tau), float(s * DT_S))
    sse, tau, d = best
    return LagFit(tau_s=tau, delay_s=d, r2=1.0 - sse / var, samples=n)


def fit_flight_log(columns: dict[str, np.ndarray]) -> LagFit:
    """:func:`fit_lag` on the airborne, fresh-state rows of a ``fly`` log (take-off to the
    end of the landing)."""
    phase = columns["phase"]
    rows = (columns["trigger"] == 0) & np.isin(phase, [Phase.SETTLE, Phase.TRAJECTORY, Phase.HOLD])
    sent = columns["out_q_enu_flu"][rows]
    if not np.isfinite(sent).all():
        sent = columns["cmd_q_enu_flu_d"][rows]
    t = columns["t_vehicle_s"][rows]
    return fit_lag(t, tilt_xy(sent), tilt_xy(columns["q_enu_flu"][rows]))
