"""A serial connection string over a pseudo-terminal: frames cross both ways, MAVLink 2."""

from __future__ import annotations

import os
import time

import pytest

from mcopter_offboard.offboard.link.mav import mavlink
from mcopter_offboard.offboard.mission.session import open_link

pytest.importorskip("serial")


def _heartbeat_frame() -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    mav.WIRE_PROTOCOL_VERSION = "2.0"
    msg = mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 6 << 16, 4)
    return msg.pack(mav)


def test_serial_link_receives_and_sends_mavlink2_over_a_pty() -> None:
    master, slave = os.openpty()
    link = open_link(f"{os.ttyname(slave)},57600", signing_key=None, log_dir=None)
    try:
        os.write(master, _heartbeat_frame())
        got: list = []
        deadline = time.monotonic() + 3.0
        while not got and time.monotonic() < deadline:
            link.wait(0.05)
            got = [m for _, m in link.recv() if m.get_type() == "HEARTBEAT"]
        assert len(got) == 1
        hb = got[0]
        assert (hb.get_srcSystem(), hb.autopilot, hb.custom_mode) == (1, 12, 6 << 16)
        link.mav.heartbeat_send(
            mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
        )
        time.sleep(0.05)
        out = os.read(master, 1024)
        assert out[0] == 0xFD  # MAVLink 2 start byte, not v1's 0xFE
        assert out[7:10] == bytes([0, 0, 0])  # message id 0 = HEARTBEAT (24-bit, little-endian)
    finally:
        link.close()
        os.close(master)
        os.close(slave)
