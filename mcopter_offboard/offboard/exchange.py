"""The running MAVLink exchange with the target vehicle, shared by set-up and the loop.

:meth:`Exchange.pump` waits up to a timeout for data and routes every message of the
target: into the :class:`~.vehicle.VehicleView`, COMMAND_ACK to the
:class:`~.vehicle.Commander`, TIMESYNC to :class:`~.timesync.Timesync` (answered), state
telemetry to the :class:`~.state.StateAssembler`, whose new samples it returns.
:meth:`Exchange.periodic` sends our HEARTBEAT and TIMESYNC requests and resends the
unacknowledged commands. Times are ``time.monotonic()`` [s].
"""

from __future__ import annotations

from .events import message_source
from .mav import Link, mavlink
from .state import StateAssembler, StateSample
from .timesync import Timesync
from .vehicle import Commander, PendingCommand, VehicleView, update_view

HEARTBEAT_PERIOD_S = 1.0
TIMESYNC_PERIOD_S = 0.5


class Exchange:
    """Receive and route, keep the link alive, disarm; nothing here decides the flight."""

    def __init__(
        self,
        link: Link,
        view: VehicleView,
        commander: Commander,
        states: StateAssembler,
        timesync: Timesync,
    ) -> None:
        self.link = link
        self.view = view
        self.commander = commander
        self.states = states
        self.timesync = timesync
        #: when our next HEARTBEAT is due (the loop never waits past it) [s]
        self.next_heartbeat_mono_s = 0.0
        self._next_timesync_mono_s = 0.0

    def pump(self, timeout_s: float) -> list[StateSample]:
        """Wait up to ``timeout_s`` for data, handle every message; return new samples."""
        samples: list[StateSample] = []
        if not self.link.wait(timeout_s):
            return samples
        for rx, msg in self.link.recv():
            sample = self._dispatch(msg, rx)
            if sample is not None:
                samples.append(sample)
        return samples

    def _dispatch(self, msg: object, rx: float) -> StateSample | None:
        if message_source(msg)[0] != self.view.system or self.view.system == 0:
            return None
        update_view(self.view, msg, rx)
        kind = msg.get_type()
        if kind == "COMMAND_ACK":
            if getattr(msg, "target_system", 0) in (0, self.link.mav.srcSystem):
                self.commander.on_ack(msg, rx)
            return None
        if kind == "TIMESYNC":
            reply = self.timesync.on_timesync(msg.tc1, msg.ts1, rx)
            if reply is not None:
                self.link.send(self.link.mav.timesync_encode(*reply))
            return None
        return self.states.on_message(msg, rx)

    def periodic(self, now: float) -> None:
        """Our HEARTBEAT (1 Hz), a TIMESYNC request (2 Hz, once a vehicle is adopted), and
        the resends and time-outs of pending commands."""
        if now >= self.next_heartbeat_mono_s:
            self.next_heartbeat_mono_s = now + HEARTBEAT_PERIOD_S
            self.link.send(
                self.link.mav.heartbeat_encode(
                    mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                    mavlink.MAV_AUTOPILOT_INVALID,
                    0,
                    0,
                    mavlink.MAV_STATE_ACTIVE,
                )
            )
        if now >= self._next_timesync_mono_s and self.view.system:
            self._next_timesync_mono_s = now + TIMESYNC_PERIOD_S
            self.link.send(self.link.mav.timesync_encode(*self.timesync.request(now)))
        self.commander.poll(now)

    def disarm(self, now: float) -> PendingCommand:
        """Send MAV_CMD_COMPONENT_ARM_DISARM(0); its acknowledgement is polled, not awaited."""
        return self.commander.send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 0.0, now_mono_s=now)
