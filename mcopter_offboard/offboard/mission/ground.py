"""On the ground, streaming idle setpoints: pre-stream, mode and arming; the disarm.

Before take-off (:data:`~..phase.GROUND`): PRESTREAM sends idle setpoints (level at the last
heading, no thrust) for ``offboard.prestream_s`` of vehicle time, then DO_SET_MODE
(OFFBOARD / GUIDED_NOGPS) -> MODE; its COMMAND_ACK -> ARM (MAV_CMD_COMPONENT_ARM_DISARM);
the arming ACK ends the sequence (the flight takes off; the next HEARTBEAT must confirm
mode and arming). Mode and arming advance on fresh state only; state stale for
``GROUND_STALE_ABORT_S``, a refusal or a vehicle clock that does not advance calls the
flight off (through DISARM if armed). After touchdown: DISARM streams idle setpoints,
waits for the autopilot's land detector (EXTENDED_SYS_STATE ON_GROUND; a vehicle that
reports no landed state is asked at once) and sends the disarm at most once per
``DISARM_RETRY_S``; a disarmed HEARTBEAT ends it, or ``DISARM_CONFIRM_S`` after an
ACCEPTED COMMAND_ACK without one, and
``DISARM_TIMEOUT_S`` without either gives exit 7 (unless the result is already not 0).
PX4 refuses a disarm ("Disarming denied: not landed") until its land detector agrees,
seconds after touchdown; so does ArduPilot. After a touchdown, if the land detector still
disagrees once the accelerometer has shown the vehicle supported at idle thrust for
``FORCE_DISARM_SUPPORTED_S`` (:mod:`.support`: on SIH a drifting height estimate keeps
PX4's detector from ever seeing ground contact), the disarm is forced (param2 21196: PX4's
Commander::disarm skips its landed check and stops the motors); logged as
``forced_disarm``. Times are ``time.monotonic()`` [s] unless named vehicle time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from .. import errors
from ..errors import Fault
from ..link.mav import mavlink
from ..output.setpoints import SetpointStream
from ..phase import Event, Kind, Phase
from ..vehicle.exchange import Exchange
from ..vehicle.state import StateSample
from ..vehicle.view import ACCEPTED, PENDING, PendingCommand
from .support import SupportEvidence

GROUND_STALE_ABORT_S = 3.0
#: the level prefixes of decoded PX4 EVENTs that name a failing check
SEVERE_EVENT_LEVELS = ("emergency:", "alert:", "critical:", "error:")
#: a refused mode switch or arm: its reason is awaited this long [s]
REFUSAL_REASON_WAIT_S = 0.5
#: touchdown -> disarm confirmed, at most [s] (PX4's land detector needs 2-4 s)
DISARM_TIMEOUT_S = 10.0
#: a refused disarm is asked again after this long [s]
DISARM_RETRY_S = 1.0
#: an accepted disarm: the HEARTBEAT that shows it is awaited this long, then the ACK is
#: taken as the vehicle's word [s] (PX4 and ArduPilot send HEARTBEAT at 1 Hz)
DISARM_CONFIRM_S = 1.5
#: after a touchdown, supported at idle thrust this long (IMU clock, :mod:`.support`) with
#: the land detector still not saying ON_GROUND: the disarm is forced [s] (PX4's detector
#: agrees 2-4 s after touchdown when its height estimate holds)
FORCE_DISARM_SUPPORTED_S = 6.0


class GroundSequence:
    """The ground phases of one flight, one cycle at a time."""

    def __init__(
        self,
        exchange: Exchange,
        stream: SetpointStream,
        prestream_s: float,
        support: SupportEvidence | None = None,
        echo: Callable[[str], None] = print,
    ) -> None:
        """``support``: the accelerometer's evidence, shared with the landing (ControlStep);
        ``echo``: where a forced disarm is told."""
        self.exchange = exchange
        self.view = exchange.view
        self.stream = stream
        self.prestream_s = prestream_s
        self._prestream_t0: float | None = None
        self._stale_since: float | None = None
        self._pending: PendingCommand | None = None
        #: a refusal waiting for its reason: (text, texts counted at the command, when)
        self._refusal: tuple[str, int, float] | None = None
        self._texts_at_command = 0
        self.support = support if support is not None else SupportEvidence()
        self.echo = echo
        self._after_touchdown = False
        #: why the disarm was forced (meta.json ``forced_disarm``), "" if it was not
        self.forced_disarm = ""

    def step(
        self, stale: Fault | None, latest: StateSample, phase: Phase, since_mono_s: float
    ) -> Event | None:
        """One ground cycle on the latest state in ``phase`` (entered at ``since_mono_s``):
        what happened (``ARMED``: arming accepted, take off), if anything."""
        self.stream.idle()
        if stale is not None:
            now = time.monotonic()
            if self._stale_since is None:
                self._stale_since = now
            elif now - self._stale_since > GROUND_STALE_ABORT_S:
                return self.abort(errors.EXIT_SETUP, "stale", f"before take-off: {stale}")
            return None
        self._stale_since = None
        if self._refusal is not None:
            return self._refusal_step()
        if phase == Phase.PRESTREAM:
            return self._prestream_step(latest.stamp_s, since_mono_s)
        if phase == Phase.MODE:
            return self._mode_step()
        if phase == Phase.ARM:
            return self._arm_step()
        return None

    def abort(self, code: int, outcome: str, text: str) -> Event:
        """Call the flight off before take-off with this result: stop, or if armed, disarm
        first (DISARM: idle setpoints until confirmed, as after touchdown)."""
        if not self.view.armed:
            return Event(Kind.ABORTED, code=code, outcome=outcome, text=text)
        self._disarm()
        return Event(Kind.ABORTED_ARMED, code=code, outcome=outcome, text=text)

    def start_disarm(self) -> Event:
        """Touchdown: disarm, streaming idle setpoints until the vehicle confirms it."""
        self._after_touchdown = True
        self._disarm()
        self.stream.idle()
        return Event(Kind.TOUCHDOWN)

    def _disarm(self) -> None:
        self._pending = None
        now = time.monotonic()
        if self._may_ask_disarm(None, now):
            self._pending = self.exchange.disarm(now)

    def disarm_cycle(self, now: float, since_mono_s: float) -> Event | None:
        """One DISARM cycle (entered at ``since_mono_s``): idle setpoint; the disarm asked
        once the land detector says landed, again at most every ``DISARM_RETRY_S``; done
        once confirmed (ACK or HEARTBEAT) or after ``DISARM_TIMEOUT_S``."""
        self.stream.idle()
        pc = self._pending
        accepted = pc is not None and pc.status == ACCEPTED
        if not self.view.armed or (accepted and now - pc.sent_mono_s > DISARM_CONFIRM_S):
            return Event(Kind.DISARMED)
        if accepted:
            return None
        if now - since_mono_s > DISARM_TIMEOUT_S:
            return Event(Kind.DISARM_UNCONFIRMED)
        if self._may_ask_disarm(pc, now):
            self._pending = self.exchange.disarm(now)
        elif self._must_force(pc, now):
            self._pending = self.exchange.disarm(now, forced=True)
        return None

    def _must_force(self, pc: PendingCommand | None, now: float) -> bool:
        """After touchdown, the land detector disagrees but the vehicle has been supported at
        idle thrust for ``FORCE_DISARM_SUPPORTED_S``: the forced disarm is due (again at most
        every ``DISARM_RETRY_S``)."""
        if not self._after_touchdown:
            return False
        latest = self.exchange.states.latest
        v_up = float(latest.state.v_enu[2]) if latest is not None else math.nan
        self.support.observe(self.view, low_thrust=True, v_up_m_s=v_up)  # idle: no thrust
        if self.support.held_s() < FORCE_DISARM_SUPPORTED_S:
            return False
        if pc is not None and not (pc.done and now - pc.sent_mono_s >= DISARM_RETRY_S):
            return False
        if not self.forced_disarm:
            self.forced_disarm = (
                f"the land detector said {self._landed_name()}; {self.support.describe()}"
            )
            self.echo(f"forcing the disarm: {self.forced_disarm}")
        return True

    def _landed_name(self) -> str:
        entry = mavlink.enums["MAV_LANDED_STATE"].get(self.view.landed_state)
        return entry.name.removeprefix("MAV_LANDED_STATE_") if entry else "nothing"

    def _may_ask_disarm(self, pc: PendingCommand | None, now: float) -> bool:
        """No disarm in flight, the land detector agrees (or reports nothing), and the
        last refusal is ``DISARM_RETRY_S`` old."""
        view = self.view
        if view.landed_state != mavlink.MAV_LANDED_STATE_UNDEFINED and not view.on_ground:
            return False
        if pc is None:
            return True
        return pc.done and now - pc.sent_mono_s >= DISARM_RETRY_S

    def _prestream_step(self, t_v: float, since_mono_s: float) -> Event | None:
        if self._prestream_t0 is None:
            self._prestream_t0 = t_v
        wall = time.monotonic() - since_mono_s
        if wall > self.prestream_s + 10.0:
            return self.abort(
                errors.EXIT_SETUP, "clock", "the vehicle clock does not advance while streaming"
            )
        if t_v - self._prestream_t0 < self.prestream_s:
            return None
        if self.view.in_offboard:
            return self._start_arming()
        params = self.view.personality.offboard_mode_params
        self._texts_at_command = self.view.text_count
        self._pending = self.exchange.commander.send(
            mavlink.MAV_CMD_DO_SET_MODE, *params, now_mono_s=time.monotonic()
        )
        return Event(Kind.MODE_REQUESTED)

    def _mode_step(self) -> Event | None:
        pc = self._pending
        if pc.status == PENDING:
            return None
        name = self.view.personality.offboard_mode_name
        if pc.status != ACCEPTED:
            return self._refused(f"vehicle refused {name}: {pc.describe()}")
        return self._start_arming()  # the next HEARTBEAT must confirm it (Reactions)

    def _start_arming(self) -> Event:
        self._texts_at_command = self.view.text_count
        self._pending = self.exchange.commander.send(
            mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0, now_mono_s=time.monotonic()
        )
        return Event(Kind.ARM_REQUESTED)

    def _arm_step(self) -> Event | None:
        pc = self._pending
        if pc.status == PENDING:
            return None
        if pc.status != ACCEPTED:
            return self._refused(f"vehicle refused to arm: {pc.describe()}")
        return Event(Kind.ARMED)

    def _refused(self, text: str) -> Event | None:
        """A refusal: its reason (STATUSTEXT, or PX4's EVENT, which may follow the ACK) and
        the replays of earlier events asked for (:mod:`..vehicle.event_replay`) are awaited
        up to ``REFUSAL_REASON_WAIT_S``, then the flight is called off with them."""
        self._refusal = (text, self._texts_at_command, time.monotonic())
        return self._refusal_step()

    def _refusal_step(self) -> Event | None:
        text, counted, since = self._refusal
        now = time.monotonic()
        new = self.view.text_count - counted
        replay = self.exchange.replay
        if (new <= 0 or replay.awaiting(now)) and now - since < REFUSAL_REASON_WAIT_S:
            return None
        texts = list(self.view.texts)
        fresh = texts[-min(new, len(texts)) :] if new > 0 else []
        # PX4 reports each failing check (error level and worse) before the denial, and only
        # when it changes: the events kept by sequence include those sent before we listened
        earlier = dict.fromkeys([*replay.texts(), *texts[-12:]])
        checks = [t for t in earlier if t.startswith(SEVERE_EVENT_LEVELS) and t not in fresh]
        reasons = checks[-3:] + fresh[-3:]
        self._refusal = None
        why = f" ({'; '.join(reasons)})" if reasons else ""
        return self.abort(errors.EXIT_SETUP, "refused", text + why)
