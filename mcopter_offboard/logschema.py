"""The one flight-log schema of ``simulate`` and ``fly``: the columns both write under the
same names, and the one flattener of a controller's ``diagnostics()``.

Both logs hold, per control instant (frames ENU / FLU, SI units):

- the reference the law tracked, :data:`REFERENCE_COLUMNS` (``ref_*``);
- the law's setpoint before any safety clipping, :data:`SETPOINT_COLUMNS` (``cmd_*`` and
  ``saturated``);
- the law's internals, ``diag_<name>`` (:func:`diagnostic_leaves`: a dataclass / mapping /
  sequence of numbers flattened recursively, nested names joined by ``.``).

Each source adds what only it knows: the simulator the true state, the measurements and the
scenario's disturbances (:data:`mcopter_offboard.harness.COLUMNS`); ``fly`` the times, phase,
state the vehicle reported and what was sent over MAVLink
(:mod:`mcopter_offboard.offboard.log.flightlog`). ``plot`` reads the shared columns of
either by these names.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields, is_dataclass

import numpy as np

from .control.interface import Reference, Setpoint

#: name -> (shape per sample, unit, meaning and frame); ``(n,)``: one per rotor
REFERENCE_COLUMNS: dict[str, tuple[str, str, str]] = {
    "ref_p_enu": ("(3,)", "m", "reference position, world ENU"),
    "ref_v_enu": ("(3,)", "m/s", "reference velocity, world ENU"),
    "ref_a_enu": ("(3,)", "m/s^2", "reference acceleration, world ENU"),
    "ref_j_enu": ("(3,)", "m/s^3", "reference jerk, world ENU"),
    "ref_yaw_rad": ("()", "rad", "reference heading, ENU (from east, counter-clockwise)"),
    "ref_yaw_rate_rad_s": ("()", "rad/s", "reference heading rate"),
}
#: name -> (shape per sample, unit, meaning and frame)
SETPOINT_COLUMNS: dict[str, tuple[str, str, str]] = {
    "cmd_rotor_speeds_rad_s": ("(n,)", "rad/s", "setpoint rotor speeds (held over the period)"),
    "cmd_thrust_n": ("()", "N", "setpoint collective thrust along body +z"),
    "cmd_torque_flu_nm": ("(3,)", "N m", "setpoint body torque, body FLU"),
    "cmd_q_enu_flu_d": ("(4,)", "-", "setpoint attitude quaternion (w, x, y, z)"),
    "cmd_w_flu_d": ("(3,)", "rad/s", "setpoint body-rate feedforward, body FLU"),
    "saturated": ("()", "bool", "the allocation clipped the setpoint"),
}
#: columns of controller internals are named ``diag_<name>`` (shape and units per law)
DIAG_PREFIX = "diag_"


def _columns(table: Mapping[str, object], prefix: str, value: object) -> dict[str, object]:
    """The columns of ``table`` read off ``value``: column ``<prefix><name>`` is its
    attribute ``<name>`` (a column without the prefix is the attribute of its own name)."""
    return {name: getattr(value, name.removeprefix(prefix)) for name in table}


def reference_columns(ref: Reference) -> dict[str, object]:
    """The :data:`REFERENCE_COLUMNS` of one reference (``ref_p_enu`` is ``ref.p_enu``)."""
    return _columns(REFERENCE_COLUMNS, "ref_", ref)


def setpoint_columns(sp: Setpoint) -> dict[str, object]:
    """The :data:`SETPOINT_COLUMNS` of one setpoint (``cmd_thrust_n`` is ``sp.thrust_n``,
    ``saturated`` is ``sp.saturated``)."""
    return _columns(SETPOINT_COLUMNS, "cmd_", sp)


def diagnostic_leaves(value: object, prefix: str = "") -> list[tuple[str, np.ndarray]]:
    """A controller's ``diagnostics()`` (a dataclass / mapping / sequence of numbers, or None)
    as (dotted name, float array) leaves; a leaf that is not numeric is left out."""
    if value is None:
        return []
    if is_dataclass(value) and not isinstance(value, type):
        items = [(f.name, getattr(value, f.name)) for f in fields(value)]
    elif isinstance(value, Mapping):
        items = list(value.items())
    else:
        try:
            return [(prefix, np.asarray(value, dtype=float))]
        except (TypeError, ValueError):
            return []
    out = []
    for name, v in items:
        out.extend(diagnostic_leaves(v, f"{prefix}.{name}" if prefix else str(name)))
    return out
