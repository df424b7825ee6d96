"""Expected failures of the offboard process: one line for the user, a documented exit code.

Exit codes of ``mcopter-offboard fly`` (see docs/offboard.md):

- 0: mission flown, landed, disarmed.
- 1: internal error (a bug in fly, its traceback printed): once streaming had begun the
  landing is handed to the autopilot (as for 5); the log keeps the rows so far with
  ``"outcome": "internal_error"``.
- 2: set-up refused (bad connection string, bad YAML, vehicle never answered, vehicle
  refused a mode or arming, unsupported output for this autopilot, arming not confirmed).
- 3: link lost in flight: streaming stopped, the autopilot's own failsafe is in charge.
- 4: a safety limit or a controller fault ended the mission early; landed under our control.
- 5: landing handed to the autopilot (state stale or the fallback failed).
- 6: the vehicle left the offboard mode or disarmed in flight (pilot, RC, its own
  failsafe): streaming stopped.
- 7: landed, but the vehicle did not confirm the disarm: check it before approaching.
- 8: tracking error beyond ``safety.max_tracking_error_m`` for ``tracking_error_s``: held,
  then landed under our control.
- 9: near the ground (below ``safety.min_height_m``) while settling or on the trajectory
  with the reference well above: held, then landed.
- 10: link latency beyond ``safety.max_link_latency_s`` in flight: held, then landed (or,
  if already landing, the landing went on).
- 11: ``safety.plausibility.max_rejected`` implausible state samples in a row (time going
  backwards or jumping, a position or attitude jump the dynamics do not allow): held at
  the newest, then landed.

A flight is "landed", exit 0, only if it was nominal: a fault or a monitor that fired ends
with its code, even when the landing that followed went well (the first code counts, the
autopilot's landing, 5, overrides it).
- 130 / 143: interrupted by SIGINT / SIGTERM (landed and disarmed after the first signal,
  or streaming stopped at once after the second).
"""

from __future__ import annotations

from dataclasses import dataclass

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_SETUP = 2
EXIT_LINK_LOST = 3
EXIT_FAULT_LANDED = 4
EXIT_AUTOPILOT_LAND = 5
EXIT_MODE_CHANGED = 6
EXIT_NOT_DISARMED = 7
EXIT_TRACKING = 8
EXIT_GROUND = 9
EXIT_LATENCY = 10
EXIT_IMPLAUSIBLE = 11
EXIT_SIGINT = 130
EXIT_SIGTERM = 143


#: the exit code of a fault by its kind (:class:`Fault`); any other kind: 4
FAULT_EXIT_CODES = {
    "tracking": EXIT_TRACKING,
    "ground": EXIT_GROUND,
    "latency": EXIT_LATENCY,
    "implausible": EXIT_IMPLAUSIBLE,
}


def fault_exit_code(kind: str) -> int:
    """The exit code of a fault of ``kind`` that ended the mission (held, landed)."""
    return FAULT_EXIT_CODES.get(kind, EXIT_FAULT_LANDED)


def no_heartbeat_message(url: str, timeout_s: float, rejected_signatures: int) -> str:
    """The "no HEARTBEAT" error; with frames rejected for their signature, it says so (the
    vehicle is there, but does not sign with our key, or does not sign at all)."""
    head = f"no HEARTBEAT from a vehicle on {url} within {timeout_s:g} s"
    if rejected_signatures > 0:
        return (
            f"{head}: {rejected_signatures} frames with a bad or missing signature: is the "
            "key the vehicle's?"
        )
    return f"{head} (is it running? udpin listens for a vehicle that sends, udpout sends first)"


class OffboardError(RuntimeError):
    """An expected failure: the message is printed as one line, ``exit_code`` is returned."""

    exit_code = EXIT_SETUP


class ConnectionStringError(OffboardError):
    """The ``--connect`` string is not one pymavlink can open."""


class LinkError(OffboardError):
    """The link could not be opened, or the vehicle never answered."""


class VehicleRefusedError(OffboardError):
    """The vehicle refused a command, or cannot fly the requested output mode."""


class ArmingNotConfirmedError(OffboardError):
    """Neither ``--arm`` nor an interactive confirmation allowed arming."""


@dataclass(frozen=True, slots=True)
class Fault:
    """What went wrong: ``kind`` (stale, tilt, rate, geofence, controller, thrust, tracking,
    ground, latency, implausible) and a one-line ``detail`` with the numbers."""

    kind: str
    detail: str

    def __str__(self) -> str:
        return f"{self.kind}: {self.detail}"
