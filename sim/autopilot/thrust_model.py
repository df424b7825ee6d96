"""The normalised-thrust model: relative thrust = f u^2 + (1 - f) u.

``u`` in [0, 1] is a normalised collective thrust (SET_ATTITUDE_TARGET ``thrust``,
SET_ACTUATOR_CONTROL_TARGET group 0 ``controls[3]``, or a position controller's output);
``f`` is PX4's THR_MDL_FAC (ArduPilot: MOT_THST_EXPO). The simulated vehicle produces the
collective force ``T = T_max (f u^2 + (1 - f) u)``, with ``T_max`` every rotor at
``omega_max``, so a client that inverts this polynomial with the parameter it reads gets
exactly the force it asked for.
"""

from __future__ import annotations

import math


def relative_thrust(u: float, factor: float) -> float:
    """T / T_max for normalised thrust ``u`` (clipped to [0, 1]) and model factor ``f``."""
    u = 0.0 if not u > 0.0 else min(u, 1.0)
    return factor * u * u + (1.0 - factor) * u


def normalised_thrust(relative: float, factor: float) -> float:
    """Inverse of :func:`relative_thrust`: ``u`` in [0, 1] giving T / T_max = ``relative``."""
    rel = 0.0 if not relative > 0.0 else min(relative, 1.0)
    if factor < 1e-9 or rel == 0.0:
        return rel
    b = 1.0 - factor
    # positive root of f u^2 + b u - rel = 0, written without cancellation
    return 2.0 * rel / (b + math.sqrt(b * b + 4.0 * factor * rel))
