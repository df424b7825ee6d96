"""On the ground, streaming idle setpoints: pre-stream, mode and arming; the disarm.

Before take-off (:data:`~.plan.GROUND`): PRESTREAM sends idle setpoints (level at the last
heading, no thrust) for ``offboard.prestream_s`` of vehicle time, then DO_SET_MODE
(OFFBOARD / GUIDED_NOGPS) -> MODE; its COMMAND_ACK -> ARM (MAV_CMD_COMPONENT_ARM_DISARM);
the arming ACK ends the sequence (the flight takes off; the next HEARTBEAT must confirm
mode and arming). Mode and arming advance on fresh state only; state stale for
``GROUND_STALE_ABORT_S``, a refusal or a vehicle clock that does not advance calls the
flight off (through DISARM if armed). After touchdown: DISARM, resent if refused, idle
setpoints until the vehicle reports disarmed or ``DISARM_TIMEOUT_S`` passed (then exit 7
unless the result is already not 0). Times are ``time.monotonic()``
[s] unless named vehicle time.
"""

from __future__ import annotations

import time

from . import errors
from .exchange import Exchange
from .mav import mavlink
from .plan import Phase
from .safety import Fault
from .setpoints import SetpointStream
from .state import StateSample
from .status import FlightStatus
from .vehicle import ACCEPTED, PENDING, PendingCommand

GROUND_STALE_ABORT_S = 3.0
DISARM_TIMEOUT_S = 5.0


class GroundSequence:
    """The ground phases of one flight, one cycle at a time."""

    def __init__(
        self,
        status: FlightStatus,
        exchange: Exchange,
        stream: SetpointStream,
        prestream_s: float,
    ) -> None:
        self.status = status
        self.exchange = exchange
        self.view = exchange.view
        self.stream = stream
        self.prestream_s = prestream_s
        self._prestream_t0: float | None = None
        self._stale_since: float | None = None
        self._pending: PendingCommand | None = None

    def step(self, stale: Fault | None, latest: StateSample) -> bool:
        """One ground cycle on the latest state; True once arming is accepted (take off)."""
        self.stream.idle()
        if stale is not None:
            now = time.monotonic()
            if self._stale_since is None:
                self._stale_since = now
            elif now - self._stale_since > GROUND_STALE_ABORT_S:
                self.abort(errors.EXIT_SETUP, "stale", f"before take-off: {stale}")
            return False
        self._stale_since = None
        phase = self.status.phase
        if phase == Phase.PRESTREAM:
            self._prestream_step(latest.stamp_s)
        elif phase == Phase.MODE:
            self._mode_step()
        elif phase == Phase.ARM:
            return self._arm_step()
        return False

    def abort(self, code: int, outcome: str, text: str) -> None:
        """Call the flight off before take-off with this result: stop, or if armed, disarm
        first (DISARM: idle setpoints until confirmed, as after touchdown)."""
        if not self.view.armed:
            self.status.stop(code, outcome, text)
            return
        self.status.set_stop_code(code, outcome, text)
        self._disarm()

    def start_disarm(self) -> None:
        """Touchdown: disarm, streaming idle setpoints until the vehicle confirms it."""
        self._disarm()
        self.stream.idle()

    def _disarm(self) -> None:
        self._pending = self.exchange.disarm(time.monotonic())
        self.status.set_phase(Phase.DISARM)

    def disarm_cycle(self, now: float) -> None:
        """One DISARM cycle: idle setpoint; done once disarmed (or after the time-out)."""
        self.stream.idle()
        status, pc = self.status, self._pending
        if not self.view.armed:
            status.set_phase(Phase.DONE)
        elif now - status.phase_since_mono_s > DISARM_TIMEOUT_S:
            status.not_disarmed()
            status.set_phase(Phase.DONE)
        elif pc is not None and pc.done and pc.status != ACCEPTED:
            self._pending = self.exchange.disarm(now)

    def _prestream_step(self, t_v: float) -> None:
        if self._prestream_t0 is None:
            self._prestream_t0 = t_v
        wall = time.monotonic() - self.status.phase_since_mono_s
        if wall > self.prestream_s + 10.0:
            self.abort(
                errors.EXIT_SETUP, "clock", "the vehicle clock does not advance while streaming"
            )
            return
        if t_v - self._prestream_t0 < self.prestream_s:
            return
        if self.view.in_offboard:
            self._start_arming()
            return
        params = self.view.personality.offboard_mode_params
        self._pending = self.exchange.commander.send(
            mavlink.MAV_CMD_DO_SET_MODE, *params, now_mono_s=time.monotonic()
        )
        self.status.set_phase(Phase.MODE)

    def _mode_step(self) -> None:
        pc = self._pending
        if pc.status == PENDING:
            return
        name = self.view.personality.offboard_mode_name
        if pc.status != ACCEPTED:
            self._refused(f"vehicle refused {name}: {pc.describe()}")
        else:  # the next HEARTBEAT must confirm it (Reactions._watch_vehicle_mode)
            self._start_arming()

    def _start_arming(self) -> None:
        self._pending = self.exchange.commander.send(
            mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0, now_mono_s=time.monotonic()
        )
        self.status.set_phase(Phase.ARM)

    def _arm_step(self) -> bool:
        pc = self._pending
        if pc.status == PENDING:
            return False
        if pc.status != ACCEPTED:
            self._refused(f"vehicle refused to arm: {pc.describe()}")
            return False
        return True

    def _refused(self, text: str) -> None:
        last = self.view.last_text()
        self.abort(errors.EXIT_SETUP, "refused", text + (f" ({last})" if last else ""))
