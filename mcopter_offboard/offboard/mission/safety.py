"""Safety monitor: every check that can end a mission, as pure functions of what it sees.

Checks (limits from :class:`~mcopter_offboard.config.mission.SafetyConfig`):

- state age > ``max_state_age_s`` -> ``stale``;
- measured tilt > ``max_tilt_deg`` -> ``tilt``; any body rate > ``max_rate_rad_s`` -> ``rate``;
- position outside the geofence box -> ``geofence``;
- (the law's output, :mod:`~..output.limits`: a setpoint with a non-finite value, or a
  controller exception -> ``controller``; commanded thrust above ``max_thrust_fraction`` of
  the maximum (it is clipped) for longer than ``thrust_limit_s`` -> ``thrust``).

Flight-quality monitors (each with its own exit code, :data:`~..errors.FAULT_EXIT_CODES`):

- ``|p - p_ref|`` > ``max_tracking_error_m`` for longer than ``tracking_error_s`` from
  lift-off to the end of the trajectory -> ``tracking``;
- settling or on the trajectory, height above the take-off point below ``min_height_m``
  while the reference is more than twice that high -> ``ground`` (unexpected ground
  proximity or contact);
- the link latency estimate (:meth:`~..vehicle.exchange.Exchange.link_latency_s`) above
  ``max_link_latency_s`` -> ``latency``;
- ``plausibility.max_rejected`` implausible state samples in a row (:mod:`..vehicle.state`) ->
  ``implausible``.

The monitor only reports a :class:`Fault`; :mod:`~mcopter_offboard.offboard.mission.flight`
decides what to do (hold, land, hand over to the autopilot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...config.mission import GeofenceConfig, SafetyConfig
from ...control.interface import VehicleState
from ..errors import Fault
from ..phase import NOMINAL, Phase
from ..vehicle.state import tilt_cos


def clamp_into_fence(p_enu: np.ndarray, fence: GeofenceConfig, margin_m: float) -> np.ndarray:
    """The point of the box shrunk by ``margin_m`` (at most half its size) nearest ``p_enu``."""
    lo = np.asarray(fence.min_m, dtype=float)
    hi = np.asarray(fence.max_m, dtype=float)
    m = np.minimum(margin_m, 0.5 * (hi - lo))
    return np.clip(np.asarray(p_enu, dtype=float), lo + m, hi - m)


@dataclass(frozen=True, slots=True)
class Checks:
    """What the checks of one state sample found: a fault of the state itself (tilt, rate,
    geofence) and one of the flight-quality monitors (None: nothing)."""

    state: Fault | None = None
    monitor: Fault | None = None


class SafetyMonitor:
    """The checks of a state sample; stateful only for the tracking timer, everything else is
    a pure check. (The law's output is checked by :class:`~..output.limits.OutputLimits`.)"""

    def __init__(self, cfg: SafetyConfig) -> None:
        self.cfg = cfg
        self._cos_tilt_max = math.cos(cfg.max_tilt_rad)
        self._tracking_since: float | None = None

    def reset(self) -> None:
        self._tracking_since = None

    def check_sample(
        self,
        state: VehicleState,
        *,
        reanchored: str,
        phase: Phase,
        ref_p_enu: np.ndarray,
        ground_z_m: float,
        lifted_off: bool,
        latency_s: float | None,
    ) -> Checks:
        """Every check of one sample flown in ``phase``: the state's own (:meth:`check_state`),
        then the first monitor that fires: an implausible state accepted as the new reference
        (``reanchored``, its reason), tracking on the mission as planned after lift-off,
        ground proximity while settling or on the trajectory (heights above ``ground_z_m``,
        the take-off point), the link latency [s]."""
        fault = Fault("implausible", reanchored) if reanchored else None
        if phase in NOMINAL and lifted_off:
            fault = fault or self.check_tracking(state, ref_p_enu)
        elif fault is None:
            self.tracking_off()
        if fault is None and phase in (Phase.SETTLE, Phase.TRAJECTORY):
            fault = self.check_ground(state.p_enu[2] - ground_z_m, ref_p_enu[2] - ground_z_m)
        return Checks(self.check_state(state), fault or self.check_latency(latency_s))

    def check_tracking(self, state: VehicleState, p_ref: np.ndarray) -> Fault | None:
        """``|p - p_ref|`` beyond ``max_tracking_error_m`` for ``tracking_error_s`` (vehicle
        time); call it on every sample it applies to, :meth:`tracking_off` on the others."""
        e = math.dist(np.asarray(state.p_enu, dtype=float), np.asarray(p_ref, dtype=float))
        limit = self.cfg.max_tracking_error_m
        if e <= limit:
            self._tracking_since = None
            return None
        if self._tracking_since is None:
            self._tracking_since = state.t_s
        lasted = state.t_s - self._tracking_since
        if lasted < self.cfg.tracking_error_s:
            return None
        return Fault("tracking", f"position error {e:.2f} m > {limit:g} m for {lasted:.2f} s")

    def tracking_off(self) -> None:
        """The tracking check does not apply (before lift-off, holding, landing)."""
        self._tracking_since = None

    def check_ground(self, height_m: float, ref_height_m: float) -> Fault | None:
        """Below ``min_height_m`` above the take-off point with the reference above twice it."""
        low = self.cfg.min_height_m
        if height_m < low and ref_height_m > 2.0 * low:
            return Fault(
                "ground",
                f"{height_m:.2f} m above the take-off point (limit {low:g} m) with the "
                f"reference at {ref_height_m:.2f} m",
            )
        return None

    def check_latency(self, latency_s: float | None) -> Fault | None:
        """The link latency estimate [s] beyond ``max_link_latency_s``."""
        limit = self.cfg.max_link_latency_s
        if latency_s is not None and latency_s > limit:
            return Fault("latency", f"link latency {latency_s * 1e3:.0f} ms > {limit * 1e3:.0f} ms")
        return None

    def check_age(self, age_s: float) -> Fault | None:
        limit = self.cfg.max_state_age_s
        if age_s > limit:
            return Fault("stale", f"state is {age_s * 1e3:.0f} ms old (limit {limit * 1e3:.0f} ms)")
        return None

    def check_state(self, state: VehicleState) -> Fault | None:
        """Tilt, body rates and geofence of a measured state."""
        c = tilt_cos(state.q_enu_flu)
        if c < self._cos_tilt_max:
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, c))))
            return Fault("tilt", f"tilt {tilt:.1f} deg > {self.cfg.max_tilt_deg:g} deg")
        w_max = max(abs(c) for c in np.asarray(state.w_flu, dtype=float).tolist())
        if w_max > self.cfg.max_rate_rad_s:
            return Fault("rate", f"body rate {w_max:.2f} rad/s > {self.cfg.max_rate_rad_s:g} rad/s")
        fence = self.cfg.geofence
        if not fence.contains(np.asarray(state.p_enu, dtype=float).tolist()):
            p = ", ".join(f"{c:.2f}" for c in state.p_enu)
            return Fault("geofence", f"position ({p}) m outside {fence.min_m} .. {fence.max_m}")
        return None
