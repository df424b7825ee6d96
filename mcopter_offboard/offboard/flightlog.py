"""The columnar flight log: one row per control cycle, saved as ``flight.npz``.

Columns (n = cycles; frames ENU/FLU; every array float64 unless said):

=========================  ======  ========================================================
column                     shape   meaning
=========================  ======  ========================================================
t_mono_s                   (n,)    companion monotonic time of the cycle [s]
t_vehicle_s                (n,)    vehicle clock of the state used [s]
t_mission_s                (n,)    vehicle time since take-off started [s] (NaN before)
t_traj_s                   (n,)    vehicle time since the trajectory started [s] (NaN before)
phase                      (n,)    int, :class:`~mcopter_offboard.offboard.plan.Phase`
trigger                    (n,)    int, 0 = fresh state, 1 = deadline watchdog
state_age_s                (n,)    age of the state sample used [s]
p_enu, v_enu               (n,3)   measured position [m], velocity [m/s]
q_enu_flu                  (n,4)   measured attitude (w, x, y, z)
w_flu                      (n,3)   measured body rates [rad/s]
ref_p_enu, ref_v_enu       (n,3)   reference position [m], velocity [m/s]
ref_a_enu                  (n,3)   reference acceleration [m/s^2]
ref_j_enu                  (n,3)   reference jerk [m/s^3]
ref_yaw_rad                (n,)    reference heading [rad]
ref_yaw_rate_rad_s         (n,)    reference heading rate [rad/s]
sp_thrust_n                (n,)    controller's collective thrust, before clipping [N]
sp_torque_flu_nm           (n,3)   controller's body torque [N m]
sp_q_enu_flu_d             (n,4)   controller's desired attitude
sp_w_flu_d                 (n,3)   controller's body-rate feedforward [rad/s]
sp_rotor_speeds_rad_s      (n,r)   controller's rotor speeds [rad/s]
sp_saturated               (n,)    1 if the allocation clipped
out_thrust_n               (n,)    thrust sent, safety-clipped and hover-corrected [N]
out_thrust_norm            (n,)    normalised thrust sent [0, 1] (NaN for rotors output)
out_q_enu_flu              (n,4)   attitude sent (after tilt clipping)
out_w_flu                  (n,3)   body rates sent [rad/s]
out_controls               (n,8)   SET_ACTUATOR_CONTROL_TARGET controls / rotor commands
hover_thrust_norm          (n,)    online hover-thrust estimate [0, 1]
thrust_scale               (n,)    estimated real / modelled thrust [-]
latency_s                  (n,)    state received -> setpoint sent [s] (NaN if nothing sent)
compute_s                  (n,)    cycle start -> setpoint sent [s]
timesync_offset_s          (n,)    vehicle clock - companion clock [s] (NaN unknown)
timesync_synced            (n,)    1 when the clocks run at the same rate
diag_<field>               (n,..)  the controller's ``diagnostics()`` fields, if it has any
=========================  ======  ========================================================

``meta.json`` next to it holds the run's description (vehicle, mission, controller, output,
rate, autopilot, outcome, exit code, timing summary, link counters).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np


class FlightRecorder:
    """Rows of named values in preallocated float64 columns (NaN where a row lacks a key).

    One numpy buffer per column, doubled when full: a row costs a few array stores and
    creates no lasting Python objects, so the log adds nothing for the garbage collector
    to walk during a long flight.
    """

    def __init__(self, capacity: int = 4096) -> None:
        self._columns: dict[str, np.ndarray] = {}
        self._rows = 0
        self._capacity = capacity

    def __len__(self) -> int:
        return self._rows

    def add(self, row: dict[str, object]) -> None:
        """Append one row; a key missing in a row gets NaN of the column's shape."""
        i = self._rows
        if i == self._capacity:
            self._grow()
        for key, value in row.items():
            col = self._columns.get(key)
            if col is None:
                col = self._new_column(key, value)
                if col is None:
                    continue
            try:
                col[i] = value
            except (ValueError, TypeError):
                continue  # a value of another shape than the column's: left NaN
        self._rows = i + 1

    def _new_column(self, key: str, value: object) -> np.ndarray | None:
        try:
            shape = np.shape(np.asarray(value, dtype=float))
        except (ValueError, TypeError):
            return None
        col = np.full((self._capacity, *shape), np.nan)
        self._columns[key] = col
        return col

    def _grow(self) -> None:
        self._capacity *= 2
        for key, col in self._columns.items():
            bigger = np.full((self._capacity, *col.shape[1:]), np.nan)
            bigger[: self._rows] = col[: self._rows]
            self._columns[key] = bigger

    def add_diagnostics(self, diag: object, row: dict[str, object]) -> None:
        """Flatten a dataclass of diagnostics into ``diag_<field>`` entries of ``row``."""
        if diag is None or not dataclasses.is_dataclass(diag):
            return
        for f in dataclasses.fields(diag):
            value = getattr(diag, f.name)
            if isinstance(value, bool | int | float | np.ndarray | np.floating):
                row[f"diag_{f.name}"] = value
            elif isinstance(value, tuple | list) and all(
                isinstance(v, int | float | np.floating) for v in value
            ):
                row[f"diag_{f.name}"] = np.asarray(value, dtype=float)

    def arrays(self) -> dict[str, np.ndarray]:
        """The columns, trimmed to the rows recorded (copies)."""
        return {key: col[: self._rows].copy() for key, col in self._columns.items()}


def save_log(directory: str | Path, columns: dict[str, np.ndarray], meta: dict) -> Path:
    """Write ``flight.npz`` and ``meta.json`` into ``directory``; returns the npz path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "flight.npz"
    np.savez_compressed(path, **columns)
    (directory / "meta.json").write_text(json.dumps(meta, indent=2, default=_json_default))
    return path


def load_log(directory: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    """Read back ``flight.npz`` and ``meta.json`` from a log directory."""
    directory = Path(directory)
    with np.load(directory / "flight.npz") as data:
        columns = {k: data[k] for k in data.files}
    meta_path = directory / "meta.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    return columns, meta


def _json_default(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.floating | np.integer):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return str(value)
