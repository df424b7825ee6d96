"""What one control cycle adds to the flight log, and the loop's timing statistics.

The columns are documented in :mod:`~mcopter_offboard.offboard.log.flightlog` (frames ENU /
FLU, SI units); each function here returns the entries of one group of them. The reference,
the law's setpoint and its diagnostics are the columns ``simulate`` writes too
(:mod:`mcopter_offboard.logschema`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..link.timesync import Timesync
from ..output.outputs import SentOutput
from ..output.thrust import HoverThrustEstimator
from ..phase import Phase
from ..vehicle.state import StateSample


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
    starts_s: tuple[float, float],
    hover: HoverThrustEstimator,
    timesync: Timesync,
) -> dict[str, object]:
    """Times, phase, the state used, the hover-thrust estimate and the clock offset;
    ``starts_s``: vehicle times when the take-off and the trajectory start [s] (NaN before
    there is a plan)."""
    st = latest.state
    takeoff_s, trajectory_s = starts_s
    return {
        "t_mono_s": now,
        "t_vehicle_s": latest.stamp_s,
        "t_mission_s": st.t_s - takeoff_s,
        "t_traj_s": st.t_s - trajectory_s,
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
