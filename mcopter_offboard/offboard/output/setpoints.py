"""The setpoint stream to the vehicle: every message sent, the last one kept for resends.

Three kinds of setpoint, built by the :class:`~.outputs.Output` of the flight: the
controller's (airborne), idle (level at the last heading, no thrust: on the ground) and
level hold (level at the last heading, the estimated hover thrust: airborne without
state). Headings are ENU [rad]; times are ``time.monotonic()`` [s], the messages'
``time_boot_ms`` counts from the flight's start [ms] and grows by at least 1 from one
fresh setpoint to the next, so that only a re-send (:meth:`SetpointStream.resend`) repeats
one: a lockstep simulator steps on fresh setpoints only, and two fresh idle setpoints
within one millisecond would otherwise look like a re-send. (PX4 and ArduPilot stamp a
SET_ATTITUDE_TARGET with their own receive time; the field is ours to use.)
"""

from __future__ import annotations

import math
import time

import numpy as np

from ...control.interface import Setpoint
from ..link.mav import Link
from .outputs import Output, SentOutput
from .thrust import HoverThrustEstimator


class SetpointStream:
    """Sends setpoints over ``link``; remembers what was sent last and when."""

    def __init__(
        self, link: Link, output: Output, hover: HoverThrustEstimator, t_start_mono_s: float
    ) -> None:
        self.link = link
        self._output = output
        self.hover = hover
        self.t_start_mono_s = t_start_mono_s
        #: the heading idle and level-hold setpoints keep (of the latest state) [rad]
        self.yaw_rad = 0.0
        #: what the last setpoint sent, for the log
        self.last_sent: SentOutput | None = None
        #: when the last setpoint (or its resend) was written [s]
        self.sent_mono_s = -math.inf
        self._last_msg: object | None = None
        self._last_time_ms = -1

    @property
    def mode(self) -> str:
        """The output mode's name (attitude, rates, thrust_torque, rotors)."""
        return self._output.mode

    @property
    def stabilised(self) -> bool:
        """Whether the autopilot stabilises the attitude (an open-loop level hold is possible)."""
        return self._output.stabilised

    def setpoint(self, sp: Setpoint, thrust_n: float, q_enu_flu: np.ndarray) -> None:
        """The controller's setpoint with the thrust [N] to command."""
        self._send(*self._output.setpoint(sp, thrust_n, q_enu_flu, self._time_ms()))

    def idle(self) -> None:
        """On the ground: level at the last heading, no thrust."""
        self._send(*self._output.idle(self.yaw_rad, self._time_ms()))

    def level_hold(self) -> None:
        """Without state: level at the last heading, the estimated hover thrust."""
        hover = self.hover.hover_thrust
        self._send(*self._output.level_hold(self.yaw_rad, hover, self._time_ms()))

    def resend(self) -> None:
        """The last setpoint again (the deadline watchdog on a late state)."""
        if self._last_msg is not None:
            self.link.send(self._last_msg)
            self.sent_mono_s = self.link.last_write_mono_s

    def _send(self, msg: object, sent: SentOutput) -> None:
        self.link.send(msg)
        self._last_msg, self.last_sent = msg, sent
        self.sent_mono_s = self.link.last_write_mono_s

    def _time_ms(self) -> int:
        """``time_boot_ms`` of a fresh setpoint: since the start, strictly increasing."""
        t = int((time.monotonic() - self.t_start_mono_s) * 1000.0)
        self._last_time_ms = max(t, self._last_time_ms + 1)
        return self._last_time_ms & 0xFFFFFFFF
