"""The MAVLink 2 dialect module the endpoint encodes and decodes with.

pymavlink picks MAVLink 1 unless ``MAVLINK20`` is set before it is imported; the endpoint
sets it and, independently of what any other importer did, uses the v2.0 ``ardupilotmega``
dialect module (a superset of ``common``) directly, so every frame it sends is MAVLink 2.
"""

from __future__ import annotations

import hashlib
import os
import time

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


#: Seconds from the Unix epoch to the MAVLink signing epoch (2015-01-01 00:00 UTC).
SIGNING_EPOCH_S = 1420070400


class _Parser(mavlink.MAVLink):
    """pymavlink's parser with the signature checked before the stream's timestamp is moved.

    pymavlink records a frame's timestamp as its stream's newest before it compares the
    hash, so one forged frame with a far-future timestamp made every genuine frame of that
    (link, system, component) "old" afterwards; here only a correct signature moves it.
    """

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
        signing = self.signing
        h = hashlib.new("sha256")
        h.update(signing.secret_key)
        h.update(msgbuf[:-6])
        if h.digest()[:6] != msgbuf[-6:]:
            return False
        tlow, thigh = self.mav_sign_unpacker.unpack(msgbuf[-12:-6])
        timestamp = tlow + (thigh << 32)
        stream = (msgbuf[-13], srcSystem, srcComponent)
        last = signing.stream_timestamps.get(stream)
        if last is not None and timestamp <= last:
            return False  # a replay, or older than what the stream already sent
        if last is None and timestamp + 6000 * 1000 < signing.timestamp:
            return False  # a new stream more than a minute behind our clock
        signing.stream_timestamps[stream] = timestamp
        signing.timestamp = max(signing.timestamp, timestamp)
        return True


def signing_timestamp() -> int:
    """Now in MAVLink signing units (10 us since 2015-01-01)."""
    return int(max(time.time() - SIGNING_EPOCH_S, 0.0) * 100_000)


def encoder(signing_key: bytes | None = None) -> tuple[mavlink.MAVLink, _Sink]:
    """A MAVLink 2 packer with our ids, and the sink its ``send`` writes frames into.

    With ``signing_key`` (32 bytes) every frame is signed (link id 0, timestamp from the
    wall clock at start, then +1 per frame and never behind a timestamp received)."""
    sink = _Sink()
    mav = mavlink.MAVLink(sink, srcSystem=SYSTEM_ID, srcComponent=COMPONENT_ID)
    if signing_key is not None:
        if len(signing_key) != 32:
            raise ValueError(f"a MAVLink 2 signing key has 32 bytes, got {len(signing_key)}")
        mav.signing.secret_key = bytes(signing_key)
        mav.signing.sign_outgoing = True
        mav.signing.allow_unsigned_callback = None
        mav.signing.link_id = 0
        mav.signing.timestamp = signing_timestamp()
    return mav, sink


def decoder(signing: object | None = None) -> mavlink.MAVLink:
    """A robust MAVLink 1/2 parser: bad frames come back as BAD_DATA, unknown ids as UNKNOWN_n.

    ``signing``: the encoder's ``MAVLinkSigning`` when signing is on, shared by every
    parser (one replay window for all sources); unsigned or badly signed frames then come
    back as BAD_DATA "Invalid signature" (no message is allowed unsigned)."""
    mav = _Parser(None)
    mav.robust_parsing = True
    if signing is not None:
        mav.signing = signing
    return mav


def reset_parser(mav: mavlink.MAVLink) -> int:
    """Drop a partial frame left in the parser; returns the number of bytes dropped."""
    left = len(mav.buf) - mav.buf_index
    mav.buf = bytearray()
    mav.buf_index = 0
    mav.expected_length = mavlink.HEADER_LEN_V1 + 2
    mav.have_prefix_error = False
    return left
