"""The MAVLink 2 dialect module the endpoint encodes and decodes with.

pymavlink picks MAVLink 1 unless ``MAVLINK20`` is set before it is imported; the endpoint
sets it and, independently of what any other importer did, uses the v2.0 ``ardupilotmega``
dialect module (a superset of ``common``) directly, so every frame it sends is MAVLink 2.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: System and component id of the simulated autopilot (MAV_COMP_ID_AUTOPILOT1).
SYSTEM_ID = 1
COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1


class _Sink:
    """File-like target of :class:`mavlink.MAVLink`: collects the packed frames."""

    def __init__(self) -> None:
        self.frames: list[bytes] = []

    def write(self, buf: bytes) -> None:
        self.frames.append(bytes(buf))


def encoder() -> tuple[mavlink.MAVLink, _Sink]:
    """A MAVLink 2 packer with our ids, and the sink its ``send`` writes frames into."""
    sink = _Sink()
    mav = mavlink.MAVLink(sink, srcSystem=SYSTEM_ID, srcComponent=COMPONENT_ID)
    return mav, sink


def decoder() -> mavlink.MAVLink:
    """A robust MAVLink 1/2 parser: bad frames come back as BAD_DATA, unknown ids as UNKNOWN_n."""
    mav = mavlink.MAVLink(None)
    mav.robust_parsing = True
    return mav


def reset_parser(mav: mavlink.MAVLink) -> int:
    """Drop a partial frame left in the parser; returns the number of bytes dropped."""
    left = len(mav.buf) - mav.buf_index
    mav.buf = bytearray()
    mav.buf_index = 0
    mav.expected_length = mavlink.HEADER_LEN_V1 + 2
    mav.have_prefix_error = False
    return left
