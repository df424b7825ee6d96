"""Expected failures of the offboard process: one line for the user, a documented exit code.

Exit codes of ``mcopter-offboard fly`` (see docs/offboard.md):

- 0: mission flown, landed, disarmed.
- 2: set-up refused (bad connection string, bad YAML, vehicle never answered, vehicle
  refused a mode or arming, unsupported output for this autopilot, arming not confirmed).
- 3: link lost in flight: streaming stopped, the autopilot's own failsafe is in charge.
- 4: a safety limit or a controller fault ended the mission early; landed under our control.
- 5: landing handed to the autopilot (state stale or the fallback failed).
- 6: the vehicle left the offboard mode or disarmed in flight (pilot, RC, its own
  failsafe): streaming stopped.
- 7: landed, but the vehicle did not confirm the disarm: check it before approaching.
- 130 / 143: interrupted by SIGINT / SIGTERM (landed and disarmed after the first signal,
  or streaming stopped at once after the second).
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_SETUP = 2
EXIT_LINK_LOST = 3
EXIT_FAULT_LANDED = 4
EXIT_AUTOPILOT_LAND = 5
EXIT_MODE_CHANGED = 6
EXIT_NOT_DISARMED = 7
EXIT_SIGINT = 130
EXIT_SIGTERM = 143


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
