"""The simulated autopilot: the commander and the control cascade of one vehicle, composed.

One :meth:`Autopilot.step` per physics step turns the measured state and the client's
setpoints into rotor speed commands: the :class:`~.commander.SimCommander` (arming, modes,
failsafes: :mod:`.commander`) updates the phase and names the target, the
:class:`~.cascade.Cascade` (position -> attitude -> rates -> allocation, motors:
:mod:`.cascade`) follows it. The MAVLink endpoint (:mod:`mcopter_sim.mavlink.core`) talks to
this class only; commands and queries go to the commander, the loops' outputs (telemetry)
come from the cascade.
"""

from __future__ import annotations

from mcopter_offboard.config import VehicleConfig

from .cascade import Cascade, Estimate
from .commander import (
    ACCEPTED,
    DENIED,
    FAILED,
    GUID_OPTIONS_THRUST,
    TEMPORARILY_REJECTED,
    UNSUPPORTED,
    Announcement,
    Result,
    SimCommander,
)
from .modes import Mode, SimPersonality
from .params import ParamStore


class Autopilot:
    """PX4- or ArduPilot-like autopilot of one simulated vehicle: :attr:`commander` and
    :attr:`cascade`; the commander's commands and queries are delegated."""

    def __init__(
        self,
        vehicle: VehicleConfig,
        personality: SimPersonality,
        params: ParamStore,
        dt_s: float,
        *,
        initial: Estimate,
        firmware: bool = False,
        **loop_hz: float,
    ) -> None:
        """``loop_hz``: the cascade's ``rate_loop_hz`` / ``position_loop_hz`` (default 500 /
        100 Hz, see :class:`~.cascade.Cascade`); ``initial``: the estimate at boot."""
        self.vehicle = vehicle
        self.personality = personality
        self.params = params
        #: the real firmware's behaviours of :mod:`.firmware` (``mcopter-sim --firmware``)
        self.firmware = firmware
        self.cascade = Cascade(
            vehicle,
            personality,
            params,
            dt_s,
            q_enu_flu=initial.q_enu_flu,
            firmware=firmware,
            **loop_hz,
        )
        self.commander = SimCommander(
            personality,
            params,
            dt_s,
            initial=initial,
            reset_loops=self.cascade.reset_loops,
            firmware=firmware,
        )
        c = self.commander
        # the commander's face, as the MAVLink endpoint calls it
        self.arm, self.disarm, self.set_mode = c.arm, c.disarm, c.set_mode
        self.takeoff, self.land, self.return_to_launch = c.takeoff, c.land, c.return_to_launch
        self.submit, self.gcs_heartbeat, self.guided_reinit = (
            c.submit,
            c.gcs_heartbeat,
            c.guided_reinit,
        )
        self.prearm_ok, self.events = c.prearm_ok, c.events
        self.true_hover_thrust = self.cascade.true_hover_thrust

    def step(self, t: float, est: Estimate, landed: bool, crashed: bool) -> list[float]:
        """One physics step at time ``t``: commander checks, the cascade, rotor speeds."""
        c, cascade = self.commander, self.cascade
        cascade.refresh_params()
        c.update(t, est, landed, crashed, cascade.thrust_norm_sp, cascade.hover_thrust)
        target = c.target(t, cascade.q_enu_flu_sp, cascade.position_gains)
        return cascade.step(est, target, landed=c.landed, since_arm_s=t - c.armed_t)

    # -- what the endpoint reads -----------------------------------------------------
    @property
    def is_px4(self) -> bool:
        return self.personality is SimPersonality.PX4

    @property
    def armed(self) -> bool:
        return self.commander.armed

    @property
    def mode(self) -> Mode:
        return self.commander.mode

    @property
    def home(self) -> tuple[float, float, float]:
        """Home position, world ENU [m] (where the vehicle was armed)."""
        return self.commander.home

    @property
    def landed(self) -> bool:
        return self.commander.landed

    @property
    def system_status(self) -> int:
        return self.commander.system_status

    @property
    def landed_state(self) -> int:
        return self.commander.landed_state

    @property
    def hover_thrust(self) -> float:
        return self.cascade.hover_thrust


__all__ = [
    "ACCEPTED",
    "DENIED",
    "FAILED",
    "GUID_OPTIONS_THRUST",
    "TEMPORARILY_REJECTED",
    "UNSUPPORTED",
    "Announcement",
    "Autopilot",
    "Estimate",
    "Result",
]
