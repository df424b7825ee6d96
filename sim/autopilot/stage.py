"""The autopilot's control cascade as an in-process stage of the simulate loop (no MAVLink).

:class:`CascadeStage` is a :data:`mcopter_sim.simulate.Stage`: at every physics step it
steps a :class:`~.cascade.Cascade` of the chosen personality (its default parameters,
the hover thrust set to the vehicle's true one, as :class:`mcopter_sim.mavlink.VehicleCore`
does) from the plant's true state, following the target the policy holds (an
:class:`~.setpoints.AttitudeSetpoint` for a law flown through the attitude or rates
output). There is no commander: the vehicle is armed and following that target throughout.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mcopter_offboard.config import VehicleConfig

from .cascade import Cascade, CascadeTarget, Estimate
from .modes import SimPersonality
from .params import ParamStore, ardupilot_specs, px4_specs

if TYPE_CHECKING:
    from ..plant import Plant


class CascadeStage:
    """One vehicle's PX4- or ArduPilot-like cascade between a policy and the rotors."""

    def __init__(
        self,
        vehicle: VehicleConfig,
        personality: SimPersonality | str,
        dt_s: float,
        *,
        q_enu_flu: tuple[float, float, float, float],
        rate_loop_hz: float = 500.0,
        position_loop_hz: float = 100.0,
    ) -> None:
        """``dt_s``: the physics step [s]; ``q_enu_flu``: the initial attitude."""
        self.personality = SimPersonality(personality)
        px4 = self.personality is SimPersonality.PX4
        hover = vehicle.mass_kg * vehicle.gravity_m_s2 / vehicle.max_thrust_n
        self.params = ParamStore((px4_specs if px4 else ardupilot_specs)(hover))
        self.cascade = Cascade(
            vehicle,
            self.personality,
            self.params,
            dt_s,
            q_enu_flu=q_enu_flu,
            rate_loop_hz=rate_loop_hz,
            position_loop_hz=position_loop_hz,
        )

    def __call__(self, plant: Plant, target: CascadeTarget) -> list[float]:
        """Rotor speeds [rad/s] for this physics step."""
        return self.cascade.step(Estimate.exact(plant.state), target, landed=plant.landed)
