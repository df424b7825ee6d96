"""The running MAVLink exchange with the target vehicle, shared by set-up and the loop.

:meth:`Exchange.pump` waits up to a timeout for data and routes every message of the
target: into the :class:`~.view.VehicleView`, COMMAND_ACK to the
:class:`~.view.Commander`, TIMESYNC to :class:`~..link.timesync.Timesync` (answered), state
telemetry to the :class:`~.state.StateAssembler`, whose new samples it returns.
:meth:`Exchange.periodic` sends our HEARTBEAT and TIMESYNC requests and resends the
unacknowledged commands. PX4's events protocol goes to :class:`~.event_replay.EventReplay`
first: it asks for the events sent before we listened and for gaps (REQUEST_EVENT, sent
here), keeps every event by sequence, and only a live EVENT goes on to the view's texts.
Times are ``time.monotonic()`` [s].

Authenticity: only the adopted autopilot's (system, component) is heard (state, status,
acknowledgements, TIMESYNC); once a vehicle is adopted, a UDP link accepts frames only from
the address that sent its HEARTBEAT and sends only there (:meth:`~..link.mav.Link.pin_peer`).

Link latency (:meth:`Exchange.link_latency_s`): the median of the last TIMESYNC round
trips of ours (:attr:`~..link.timesync.Timesync.round_trips_s`: what a state takes to
reach us plus what a setpoint takes to reach the vehicle); when the clocks are
synchronised, at least the median vehicle-clock age of the state samples at their receipt
plus half that round trip. Only samples received up to the newest round trip that found
the clocks synchronised count, with that round trip's offset: a lockstep simulator whose
clock slows down while it waits for lost setpoints makes every later sample look old until
the next round trip shows the clocks apart (the monitor then fired on a 2 ms link,
docs/reliability.md "mixed").
"""

from __future__ import annotations

import statistics
from collections import deque

from ..link.mav import Link, mavlink
from ..link.timesync import Timesync
from .event_replay import PROTOCOL_TYPES, EventReplay, RequestEvent
from .state import StateAssembler, StateSample
from .view import Commander, PendingCommand, VehicleView, is_target, update_view

HEARTBEAT_PERIOD_S = 1.0
TIMESYNC_PERIOD_S = 0.5
#: state samples whose median vehicle-clock age at receipt enters the estimate
AGE_WINDOW = 32
#: receipts kept for it: more than a TIMESYNC period of state samples at 250 Hz
RECEIPTS_KEPT = 256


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
        self._pinned = False
        #: (companion receipt time, vehicle stamp) of recent state samples [s]
        self._receipts: deque[tuple[float, float]] = deque(maxlen=RECEIPTS_KEPT)
        #: the largest latency estimate made (meta.json link_latency_max_s) [s]
        self.latency_max_s = 0.0
        self._latency_s: float | None = None
        #: messages of the target system from another component (ignored)
        self.foreign_components = 0
        #: PX4's events by sequence, replays requested (module docstring)
        self.replay = EventReplay()

    def pump(self, timeout_s: float) -> list[StateSample]:
        """Wait up to ``timeout_s`` for data, handle every message; return new samples."""
        samples: list[StateSample] = []
        self._pin()
        if not self.link.wait(timeout_s):
            return samples
        for rx, msg in self.link.recv():
            sample = self._dispatch(msg, rx)
            if sample is not None:
                samples.append(sample)
                self._receipts.append((sample.rx_mono_s, sample.stamp_s))
        return samples

    def _pin(self) -> None:
        """Once a vehicle is adopted: hear and answer only its UDP address (if known)."""
        if not self._pinned and self.view.system:
            self._pinned = True
            self.link.pin_peer(self.view.system, self.view.component)

    def link_latency_s(self) -> float | None:
        """The link latency estimate [s] (module docstring); None before 3 round trips. It
        changes only with a round trip (:meth:`update_latency`), not per control cycle."""
        return self._latency_s

    def update_latency(self) -> None:
        """Make the estimate again from the round trips and the checked receipt ages."""
        round_trips = self.timesync.round_trips_s
        if len(round_trips) < 3:
            return
        rtt = statistics.median(round_trips)
        latency = rtt
        ages = self._checked_receipt_ages()
        if len(ages) >= AGE_WINDOW // 4:
            latency = max(latency, statistics.median(ages) + 0.5 * rtt)
        self.latency_max_s = max(self.latency_max_s, latency)
        self._latency_s = latency

    def _checked_receipt_ages(self) -> list[float]:
        """Vehicle-clock ages at receipt [s] of the last ``AGE_WINDOW`` samples received up to
        the newest synchronised round trip, with its offset (module docstring)."""
        checked, offset = self.timesync.checked_mono_s, self.timesync.offset_s
        if checked is None or offset is None:
            return []
        ages = [rx + offset - stamp for rx, stamp in self._receipts if rx <= checked]
        return ages[-AGE_WINDOW:]

    def _dispatch(self, msg: object, rx: float) -> StateSample | None:
        if not is_target(self.view, msg):
            if self.view.system and msg.get_srcSystem() == self.view.system:
                self.foreign_components += 1
            return None
        kind = msg.get_type()
        if kind in PROTOCOL_TYPES and not self._on_events_protocol(msg, rx):
            return None
        update_view(self.view, msg, rx)
        if kind == "COMMAND_ACK":
            if getattr(msg, "target_system", 0) in (0, self.link.mav.srcSystem):
                self.commander.on_ack(msg, rx)
            return None
        if kind == "TIMESYNC":
            reply = self.timesync.on_timesync(msg.tc1, msg.ts1, rx)
            if reply is not None:
                self.link.send(self.link.mav.timesync_encode(*reply))
            else:  # an answer to a request: a new round trip
                self.update_latency()
            return None
        return self.states.on_message(msg, rx)

    def _on_events_protocol(self, msg: object, rx: float) -> bool:
        """Feed the events protocol, send the requests it makes; True for a live EVENT."""
        live = self.replay.on_message(msg, self.view.events, rx)
        for first, last in self.replay.take_requests():
            self.link.send(RequestEvent(first, last, self.view.system, self.view.component))
        return live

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
        self._pin()
        if now >= self._next_timesync_mono_s and self.view.system:
            self._next_timesync_mono_s = now + TIMESYNC_PERIOD_S
            tc1, ts1 = self.timesync.request(now)
            self.link.send(self.link.mav.timesync_encode(tc1, ts1))
        self.commander.poll(now)

    def disarm(self, now: float) -> PendingCommand:
        """Send MAV_CMD_COMPONENT_ARM_DISARM(0); its acknowledgement is polled, not awaited."""
        return self.commander.send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 0.0, now_mono_s=now)
