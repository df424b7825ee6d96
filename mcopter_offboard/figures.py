"""PNG figures of one flight, matching the paper's Figs. 3-7 (sec. 5).

- Fig. 3 ``fig3_disturbance.png``: the aerodynamic acceleration profile (world ENU) and the
  wind, with the parameter event marked;
- Fig. 4 ``fig4_position.png``: x, y, z against the reference, and the position error;
- Fig. 5 ``fig5_angles.png``: roll, pitch, yaw (ZYX Euler of q_enu_flu) and the setpoint's;
- Fig. 6 ``fig6_path3d.png``: the 3D path in the earth frame against the reference;
- Fig. 7 ``fig7_rotor_speeds.png``: the control, i.e. the commanded rotor speeds.

Matplotlib's object API with the Agg canvas (no pyplot, no global state, no display).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from .harness import FlightLog
from .metrics import position_error_m

if TYPE_CHECKING:
    from matplotlib.axes import Axes

_AXES = ("x (east)", "y (north)", "z (up)")
_DPI = 110


def euler_zyx(q: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] (ZYX, body FLU -> world ENU) of (..., 4) quaternions (w, x, y, z)."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def _event_times(log: FlightLog) -> np.ndarray:
    """Instants where the plant's mass scale changes [s]."""
    change = np.flatnonzero(np.diff(log.mass_scale) != 0.0) + 1
    return log.t_s[change]


def _mark_events(ax: Axes, log: FlightLog) -> None:
    for t in _event_times(log):
        ax.axvline(t, color="0.5", lw=0.8, ls=":")


def _title(log: FlightLog, what: str) -> str:
    return f"{what}: {log.controller} on {log.scenario}"


def fig_disturbance(log: FlightLog) -> Figure:
    fig = Figure(figsize=(8, 6), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for i, ax in enumerate(axes[:3]):
        ax.plot(log.t_s, log.dist_accel_enu_m_s2[:, i], color="C3")
        ax.set_ylabel(f"a_{'xyz'[i]} [m/s²]")
        _mark_events(ax, log)
    for i in range(3):
        axes[3].plot(log.t_s, log.wind_enu_m_s[:, i], label=_AXES[i])
    axes[3].set_ylabel("wind [m/s]")
    axes[3].legend(fontsize="small", ncols=3)
    axes[3].set_xlabel("t [s]")
    fig.suptitle(_title(log, "Aerodynamic acceleration and wind (ENU)"))
    return fig


def fig_position(log: FlightLog) -> Figure:
    fig = Figure(figsize=(8, 7), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for i, ax in enumerate(axes[:3]):
        ax.plot(log.t_s, log.ref_p_enu[:, i], "k--", lw=1.0, label="reference")
        ax.plot(log.t_s, log.true_p_enu[:, i], color="C0", label="true")
        ax.set_ylabel(f"{_AXES[i]} [m]")
        _mark_events(ax, log)
    axes[0].legend(fontsize="small")
    axes[3].plot(log.t_s, 100.0 * position_error_m(log), color="C3")
    axes[3].set_ylabel("|error| [cm]")
    axes[3].set_xlabel("t [s]")
    _mark_events(axes[3], log)
    fig.suptitle(_title(log, "Translational motion"))
    return fig


def fig_angles(log: FlightLog) -> Figure:
    fig = Figure(figsize=(8, 6), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    true = np.degrees(euler_zyx(log.true_q_enu_flu))
    desired = np.degrees(euler_zyx(log.cmd_q_enu_flu_d))
    for i, (ax, name) in enumerate(zip(axes, ("roll", "pitch", "yaw"), strict=True)):
        ax.plot(log.t_s, desired[:, i], "k--", lw=1.0, label="setpoint")
        ax.plot(log.t_s, true[:, i], color="C1", label="true")
        ax.set_ylabel(f"{name} [deg]")
        _mark_events(ax, log)
    axes[0].legend(fontsize="small")
    axes[2].set_xlabel("t [s]")
    fig.suptitle(_title(log, "Rotational motion (ZYX angles)"))
    return fig


def fig_path3d(log: FlightLog) -> Figure:
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    ax.plot(*log.ref_p_enu.T, "k--", lw=1.0, label="reference")
    ax.plot(*log.true_p_enu.T, color="C0", label="true")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_zlabel("z up [m]")
    ax.legend(fontsize="small")
    fig.suptitle(_title(log, "Trajectory in the earth frame"))
    return fig


def fig_rotor_speeds(log: FlightLog) -> Figure:
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    for i in range(log.cmd_rotor_speeds_rad_s.shape[1]):
        ax.plot(log.t_s, log.cmd_rotor_speeds_rad_s[:, i], lw=1.0, label=f"rotor {i + 1}")
    sat = log.saturated
    if sat.any():
        ax.plot(log.t_s[sat], np.full(sat.sum(), np.nanmax(log.cmd_rotor_speeds_rad_s)), "r|",
                label="saturated")  # fmt: skip
    _mark_events(ax, log)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("rotor speed command [rad/s]")
    ax.legend(fontsize="small", ncols=5)
    fig.suptitle(_title(log, "Control law (rotor speeds)"))
    return fig


FIGURES = {
    "fig3_disturbance.png": fig_disturbance,
    "fig4_position.png": fig_position,
    "fig5_angles.png": fig_angles,
    "fig6_path3d.png": fig_path3d,
    "fig7_rotor_speeds.png": fig_rotor_speeds,
}


def write_figures(log: FlightLog, out_dir: str | Path) -> list[Path]:
    """Draw the five figures of ``log`` into ``out_dir`` (created); returns the PNG paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in FIGURES.items():
        path = out / name
        draw(log).savefig(path, dpi=_DPI)
        paths.append(path)
    return paths
