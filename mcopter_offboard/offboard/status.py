"""Where a flight is and how it will end: the phase, the exit code, outcome word and message.

Shared by the loop (:mod:`~mcopter_offboard.offboard.flight`), the ground sequence
(:mod:`~mcopter_offboard.offboard.ground`), the control step
(:mod:`~mcopter_offboard.offboard.control_step`) and the safety reactions
(:mod:`~mcopter_offboard.offboard.reactions`); times are ``time.monotonic()`` [s].
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from . import errors
from .plan import Phase


@dataclass
class FlightStatus:
    """The current phase (and since when), the result so far, the faults noted."""

    phase: Phase = Phase.PRESTREAM
    phase_since_mono_s: float = 0.0
    exit_code: int = errors.EXIT_OK
    outcome: str = "landed"
    message: str = ""
    faults: list[str] = field(default_factory=list)

    def set_phase(self, phase: Phase) -> None:
        """Enter ``phase``; ``phase_since_mono_s`` restarts only if it is a new one."""
        if phase != self.phase:
            self.phase = phase
            self.phase_since_mono_s = time.monotonic()

    def stop(self, code: int, outcome: str, text: str) -> None:
        """End the flight at once (streaming stops) with this result."""
        self.exit_code, self.outcome, self.message = code, outcome, text
        self.set_phase(Phase.STOPPED)

    def note(self, text: str) -> None:
        """Append ``text`` to the message ("; " between notes)."""
        self.message = f"{self.message}; {text}" if self.message else text

    def fault_landed(self, outcome: str, text: str, code: int = errors.EXIT_FAULT_LANDED) -> None:
        """A fault ended the mission, we land: exit ``code`` (4, or a monitor's own) unless
        the result is already not 0."""
        if self.exit_code == errors.EXIT_OK:
            self.exit_code, self.outcome, self.message = code, outcome, text

    def handed_to_autopilot(self, reason: str) -> None:
        """The autopilot lands for ``reason``: exit 5, whatever the result was."""
        self.exit_code, self.outcome = errors.EXIT_AUTOPILOT_LAND, "autopilot_land"
        self.message = f"{reason}: landing handed to the autopilot"

    def not_disarmed(self) -> None:
        """The disarm was never confirmed: noted; exit 7 unless the result is already not 0."""
        self.note("the vehicle did not confirm the disarm")
        if self.exit_code == errors.EXIT_OK:
            self.exit_code, self.outcome = errors.EXIT_NOT_DISARMED, "not_disarmed"

    def set_stop_code(self, code: int, outcome: str, text: str) -> None:
        """This result, unless an earlier one is worse than a fault landing."""
        if self.exit_code in (errors.EXIT_OK, errors.EXIT_FAULT_LANDED):
            self.exit_code, self.outcome, self.message = code, outcome, text
