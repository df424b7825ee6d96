"""What one control cycle adds to the flight log, and the loop's timing statistics.

The columns are documented in :mod:`~mcopter_offboard.offboard.flightlog` (frames ENU /
FLU, SI units); each function here returns the entries of one group of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.interface import Reference, Setpoint
from .outputs import SentOutput
from .plan import Phase, Plan
from .state import StateSample
from .thrust import HoverThrustEstimator
from .timesync import Timesync


@dataclass
class Timing:
    """Counts and per-cycle times [s] of the loop, summarised into ``meta.json`` [ms]."""

    cycles: int = 0
    state_cycles: int = 0
    missed_deadlines: int = 0
    superseded: int = 0
    latencies: list[float] = field(default_factory=list)
    computes: list[float] = field(default_factory=list)

    def add_state_cycle(self, latency_s: float, compute_s: float) -> None:
        """A setpoint sent on a fresh state: state received -> sent, cycle start -> sent."""
        self.state_cycles += 1
        self.latencies.append(latency_s)
        self.computes.append(compute_s)

    def summary(self) -> dict[str, float]:
        """The counts, and latency / compute percentiles [ms] (NaN without state cycles)."""
        lat = np.array(self.latencies) * 1e3
        comp = np.array(self.computes) * 1e3

        def pct(a: np.ndarray, q: float) -> float:
            return float(np.percentile(a, q)) if a.size else float("nan")

        return {
            "cycles": self.cycles,
            "state_cycles": self.state_cycles,
            "missed_deadlines": self.missed_deadlines,
            "superseded_samples": self.superseded,
            "latency_ms_p50": pct(lat, 50),
            "latency_ms_p99": pct(lat, 99),
            "latency_ms_max": float(lat.max()) if lat.size else float("nan"),
            "compute_ms_p50": pct(comp, 50),
            "compute_ms_p99": pct(comp, 99),
        }


def state_columns(
    now: float,
    latest: StateSample,
    phase: Phase,
    plan: Plan | None,
    hover: HoverThrustEstimator,
    timesync: Timesync,
) -> dict[str, object]:
    """Times, phase, the state used, the hover-thrust estimate and the clock offset."""
    st = latest.state
    return {
        "t_mono_s": now,
        "t_vehicle_s": latest.stamp_s,
        "t_mission_s": st.t_s - plan.segments[0].t0_s if plan else math.nan,
        "t_traj_s": plan.trajectory_time(st.t_s) if plan else math.nan,
        "phase": int(phase),
        "p_enu": st.p_enu,
        "v_enu": st.v_enu,
        "q_enu_flu": st.q_enu_flu,
        "w_flu": st.w_flu,
        "hover_thrust_norm": hover.hover_thrust,
        "thrust_scale": hover.scale,
        "timesync_offset_s": timesync.offset_s if timesync.offset_s is not None else math.nan,
        "timesync_synced": float(timesync.synced),
    }


def sent_columns(sent: SentOutput, compute_s: float) -> dict[str, object]:
    """What the cycle sent, and how long after its start [s]."""
    return {
        "out_thrust_norm": sent.thrust_norm,
        "out_q_enu_flu": sent.q_enu_flu,
        "out_w_flu": sent.w_flu,
        "out_controls": sent.controls,
        "compute_s": compute_s,
    }


def reference_columns(ref: Reference) -> dict[str, object]:
    """The reference the law tracked (world ENU [m, m/s, m/s^2, m/s^3], heading [rad])."""
    return {
        "ref_p_enu": ref.p_enu,
        "ref_v_enu": ref.v_enu,
        "ref_a_enu": ref.a_enu,
        "ref_j_enu": ref.j_enu,
        "ref_yaw_rad": ref.yaw_rad,
        "ref_yaw_rate_rad_s": ref.yaw_rate_rad_s,
    }


def setpoint_columns(sp: Setpoint) -> dict[str, object]:
    """The law's setpoint, before safety clipping (thrust [N], torque FLU [N m], ...)."""
    return {
        "sp_thrust_n": sp.thrust_n,
        "sp_torque_flu_nm": sp.torque_flu_nm,
        "sp_q_enu_flu_d": sp.q_enu_flu_d,
        "sp_w_flu_d": sp.w_flu_d,
        "sp_rotor_speeds_rad_s": sp.rotor_speeds_rad_s,
        "sp_saturated": float(sp.saturated),
    }


def controller_diagnostics(controller: object) -> object:
    """The controller's ``diagnostics()``, or None if it has none or it fails."""
    fn = getattr(controller, "diagnostics", None)
    if not callable(fn):
        return None
    try:
        return fn()
    except Exception:
        return None
