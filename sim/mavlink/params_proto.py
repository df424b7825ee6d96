"""The parameter protocol (PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET -> PARAM_VALUE).

Wire encoding of ``param_value`` (a float32 field) as the autopilots do it:

- PX4 (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE): an INT32 parameter's four bytes
  are sent as they are, reinterpreted as a float: ``struct.unpack('<i',
  struct.pack('<f', msg.param_value))[0]`` recovers the integer. A PARAM_SET of an INT32
  parameter must carry its value the same way.
- ArduPilot (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST): ``param_value = float(int)``.

A PARAM_SET that is refused (unknown name: no reply; read-only, non-finite, not an
integer, outside the documented range: the current value is sent back unchanged) is
counted in SIM_ERR_RANGE.
"""

from __future__ import annotations

import math
import struct

from ..autopilot.modes import SimPersonality
from ..autopilot.params import ParamStore
from .dialect import mavlink

TYPE_OF_KIND = {"f": mavlink.MAV_PARAM_TYPE_REAL32, "i": mavlink.MAV_PARAM_TYPE_INT32}


def encode_value(value: float, kind: str, personality: SimPersonality) -> float:
    """``param_value`` on the wire for a parameter of ``kind`` ("f" or "i")."""
    if kind == "i" and personality is SimPersonality.PX4:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return float(value)


def decode_value(wire: float, kind: str, personality: SimPersonality) -> float | None:
    """The value a PARAM_SET carries; None if it cannot be decoded."""
    if kind == "i" and personality is SimPersonality.PX4:
        try:
            return struct.unpack("<i", struct.pack("<f", wire))[0]
        except (OverflowError, struct.error):
            return None
    if not math.isfinite(wire):
        return None
    return float(wire)


def param_value(
    mav: mavlink.MAVLink, store: ParamStore, name: str, personality: SimPersonality
) -> mavlink.MAVLink_param_value_message:
    """PARAM_VALUE of parameter ``name``."""
    spec = store.spec(name)
    return mav.param_value_encode(
        name.encode("ascii"),
        encode_value(store.get(name), spec.kind, personality),
        TYPE_OF_KIND[spec.kind],
        len(store),
        store.index(name),
    )
