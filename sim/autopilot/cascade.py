"""The simulated autopilot's control cascade: a target in, rotor speeds out (ENU / FLU, SI).

One :meth:`Cascade.step` per physics step follows a :data:`CascadeTarget` from an
:class:`Estimate`. Loop rates are multiples of the physics step: rate + attitude loop at
``rate_loop_hz`` (default 500 Hz: every 2nd step at 1 kHz), position loop at
``position_loop_hz`` (default 100 Hz). What runs depends on the target:

- :class:`~.position_control.PositionTarget`: position control -> attitude + thrust ->
  attitude control -> body rates -> rate control -> torque -> allocation;
- :class:`~.setpoints.AttitudeSetpoint` with an attitude: attitude control -> ...; without
  one (rate mode): rate control -> ...; with a climb rate instead of thrust (ArduPilot
  GUIDED without GUID_OPTIONS bit 3): the vertical velocity loop gives the thrust;
- :class:`~.setpoints.ActuatorSetpoint`: allocation;
- :class:`~.setpoints.RotorSetpoint`: straight to the rotors;
- :data:`IDLE`: armed on the ground, motors at idle, loops reset; None: disarmed, stopped.

Collective thrust ``u`` is linear in force, ``T = u T_max`` (T_max every rotor at
``omega_max``): both autopilots invert their thrust curve parameter on the motors (PX4
THR_MDL_FAC in FunctionMotors::updateValues, ArduPilot MOT_THST_EXPO in
AP_Motors_Thrust_Linearization.cpp), which, set right, makes the input linear. With
``firmware`` the cascade adds the real firmware's motor behaviours (:mod:`.firmware`):
SIH's first-order force lag SIM_MOT_TAU, the thrust curves, ArduPilot's spool-up
MOT_SPOOL_TIME and angle boost ATC_ANGLE_BOOST. The cascade knows no modes: which target
to follow is the commander's choice (:mod:`.commander`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mcopter_offboard.config import VehicleConfig

from . import quat
from .allocation import ControlAllocator
from .ardupilot_input import AttitudeTarget, InputShaping
from .attitude_control import AttitudeGains, rate_setpoint
from .firmware import angle_boost, inverse_thrust_curve, spool_fraction, thrust_curve
from .gains import cascade_gains
from .modes import SimPersonality
from .params import ParamStore
from .position_control import NAN, PositionController, PositionGains, PositionTarget
from .quat import Quat, Vec
from .rate_control import RateController
from .setpoints import ActuatorSetpoint, AttitudeSetpoint, RotorSetpoint

if TYPE_CHECKING:
    from ..state import RigidBodyState


@dataclass(frozen=True, slots=True)
class Estimate:
    """The state the autopilot believes: world ENU position [m] and velocity [m/s],
    attitude ``q_enu_flu`` (w, x, y, z; body FLU -> ENU), body rates FLU [rad/s]."""

    p_enu_m: Vec
    v_enu_m_s: Vec
    q_enu_flu: Quat
    w_flu_rad_s: Vec

    @classmethod
    def exact(cls, state: RigidBodyState) -> Estimate:
        """The plant's true state as the estimate (the simulated autopilot's estimator)."""
        return cls(
            tuple(state.p_enu.tolist()),
            tuple(state.v_enu.tolist()),
            tuple(state.q_enu_flu.tolist()),
            tuple(state.w_flu.tolist()),
        )


@dataclass(frozen=True, slots=True)
class Idle:
    """Armed on the ground: motors at idle (omega_min), loops reset."""


IDLE = Idle()

CascadeTarget = PositionTarget | AttitudeSetpoint | ActuatorSetpoint | RotorSetpoint | Idle


class Cascade:
    """PX4-style position -> attitude -> rate -> allocation cascade of one vehicle."""

    def __init__(
        self,
        vehicle: VehicleConfig,
        personality: SimPersonality | str,
        params: ParamStore,
        dt_s: float,
        *,
        q_enu_flu: Quat,
        rate_loop_hz: float = 500.0,
        position_loop_hz: float = 100.0,
        firmware: bool = False,
    ) -> None:
        """``params``: the personality's store (gains read from it whenever it changes);
        ``q_enu_flu``: the initial attitude (the first attitude setpoint)."""
        self.vehicle = vehicle
        self.personality = SimPersonality(personality)
        self.params = params
        self.firmware = firmware
        self.dt_s = float(dt_s)
        self.alloc = ControlAllocator.from_vehicle(vehicle)
        self.n = vehicle.n_rotors
        self._k_rate = max(1, round(1.0 / (rate_loop_hz * self.dt_s)))
        self._k_pos = max(self._k_rate, round(1.0 / (position_loop_hz * self.dt_s)))
        self._k_pos -= self._k_pos % self._k_rate
        self._k = 0
        self.rate_ctrl = RateController()
        self.pos_ctrl = PositionController(gravity_m_s2=vehicle.gravity_m_s2)
        self.att_gains = AttitudeGains()
        self.input_shaping = InputShaping()
        #: ArduCopter firmware: the attitude target its inputs steer (None: not in use)
        self._ap_target: AttitudeTarget | None = None
        self._param_version = -1
        self.refresh_params()
        #: outputs of the last loop (telemetry): attitude, body rates, normalised thrust,
        #: position target with the velocity setpoint (None: not position-controlled)
        self.q_enu_flu_sp: Quat = q_enu_flu
        self.w_flu_sp_rad_s: Vec = (0.0, 0.0, 0.0)
        self.thrust_norm_sp = 0.0
        self.position_sp: PositionTarget | None = None
        self.omega_rad_s: list[float] = [0.0] * self.n
        self.saturated = False
        #: firmware: the rotors' force fractions commanded and (after SIM_MOT_TAU) produced
        self._force_cmd: list[float] = [0.0] * self.n
        self._force: list[float] = [0.0] * self.n
        self._att_cmd: tuple[Quat, float, float | None] | None = None

    # -- parameters ------------------------------------------------------------------
    @property
    def is_px4(self) -> bool:
        return self.personality is SimPersonality.PX4

    def refresh_params(self) -> None:
        """Gains from the parameter store (:mod:`.gains`), if it changed since the last call."""
        if self.params.version == self._param_version:
            return
        self._param_version = self.params.version
        g = cascade_gains(self.params, px4=self.is_px4, firmware=self.firmware, alloc=self.alloc)
        self.rate_ctrl.gains = g.rate
        self.att_gains = g.attitude
        self.pos_ctrl.gains = g.position
        self.input_shaping = g.shaping

    @property
    def position_gains(self) -> PositionGains:
        return self.pos_ctrl.gains

    @property
    def hover_thrust(self) -> float:
        """The hover thrust parameter (MPC_THR_HOVER / MOT_THST_HOVER), normalised."""
        name = "MPC_THR_HOVER" if self.is_px4 else "MOT_THST_HOVER"
        return self.params.value(name, 0.5)

    def true_hover_thrust(self) -> float:
        """Normalised thrust that holds the nominal weight (the input is linear in force)."""
        return self.vehicle.mass_kg * self.vehicle.gravity_m_s2 / self.vehicle.max_thrust_n

    def reset_loops(self) -> None:
        """Zero the rate and position loops' integrators and filters."""
        self.rate_ctrl.reset()
        self.pos_ctrl.reset()

    # -- the step --------------------------------------------------------------------
    def step(
        self,
        est: Estimate,
        target: CascadeTarget | None,
        *,
        landed: bool,
        since_arm_s: float = math.inf,
    ) -> list[float]:
        """One physics step: rotor speeds [rad/s] following ``target`` (None: disarmed)
        from ``est``; ``landed``: the vehicle believes it is on the ground;
        ``since_arm_s``: time since arming [s] (ArduPilot firmware's spool-up)."""
        self._k += 1
        self.refresh_params()
        if target is None:
            self.omega_rad_s = [0.0] * self.n
            self._force = [0.0] * self.n
            self.thrust_norm_sp = 0.0
            return self.omega_rad_s
        if isinstance(target, RotorSetpoint):
            self.omega_rad_s = list(target.omega_rad_s)
            return self.omega_rad_s
        spool = self._spool(since_arm_s)
        if spool == 0.0:  # ArduCopter's arming delay: motors shut down
            self._idle()
            self.omega_rad_s = [0.0] * self.n
            return self.omega_rad_s
        if self._k % self._k_rate == 0:
            self._control(est, target, landed)
        if self.firmware and self.params.value("SIM_MOT_TAU", 0.0) > 0.0:
            self.omega_rad_s = self._lag_motors(self.params.value("SIM_MOT_TAU", 0.0))
        if spool < 1.0:
            return [w * math.sqrt(spool) for w in self.omega_rad_s]
        return self.omega_rad_s

    def _lag_motors(self, tau_s: float) -> list[float]:
        """Firmware: SIH's motor, a first-order lag of each rotor's force (SIH_T_TAU), not
        of its speed; the rotor speeds that give the lagged forces."""
        a = 1.0 - math.exp(-self.dt_s / tau_s)
        self._force = [f + a * (c - f) for f, c in zip(self._force, self._force_cmd, strict=True)]
        return self.alloc.rotor_speeds(self._force).tolist()

    def _spool(self, since_arm_s: float) -> float:
        """ArduPilot firmware: the motors' share of their output (arming delay, spool-up)."""
        if not self.firmware or self.is_px4:
            return 1.0
        return spool_fraction(since_arm_s, self.params.value("MOT_SPOOL_TIME", 0.5))

    def _control(self, est: Estimate, target: CascadeTarget, landed: bool) -> None:
        """Rate tick: the loops the target needs."""
        dt = self.dt_s * self._k_rate
        if isinstance(target, Idle):
            self._idle()
        elif isinstance(target, ActuatorSetpoint):
            self._allocate(target.torque_flu_norm, target.thrust_norm)
            self.position_sp = None
        elif isinstance(target, AttitudeSetpoint):
            self._follow_attitude(est, target, landed, dt)
        elif isinstance(target, PositionTarget):
            self._follow_position(est, target, landed, dt)

    def _follow_position(
        self, est: Estimate, target: PositionTarget, landed: bool, dt: float
    ) -> None:
        if self._k % self._k_pos == 0 or self._att_cmd is None:
            cmd = self.pos_ctrl.update(
                target,
                est.p_enu_m,
                est.v_enu_m_s,
                quat.yaw_of(est.q_enu_flu),
                self.dt_s * self._k_pos,
                self.hover_thrust,
                landed,
            )
            self._att_cmd = (cmd.q_sp, cmd.thrust, cmd.yaw_rate_ff)
            self.position_sp = PositionTarget(
                p_enu_m=target.p_enu_m,
                v_enu_m_s=self.pos_ctrl.vel_sp,
                a_enu_m_s2=target.a_enu_m_s2,
                yaw_enu_rad=target.yaw_enu_rad,
            )
        q_sp, thrust, yaw_ff = self._att_cmd
        self._attitude(est, q_sp, thrust, yaw_ff, None, landed, dt)

    def _follow_attitude(
        self, est: Estimate, sp: AttitudeSetpoint, landed: bool, dt: float
    ) -> None:
        """Attitude or rate target with thrust or (ArduPilot) a climb rate."""
        self.position_sp = None
        if sp.climb_rate_m_s is not None:
            if landed and sp.climb_rate_m_s <= 0.0:
                self._idle()
                return
            target = PositionTarget(v_enu_m_s=(NAN, NAN, sp.climb_rate_m_s))
            cmd = self.pos_ctrl.update(
                target, est.p_enu_m, est.v_enu_m_s, 0.0, dt, self.hover_thrust, landed
            )
            cos_tilt = max(quat.dcm_z(est.q_enu_flu)[2], 0.5)
            thrust = min(cmd.thrust_vector[2] / cos_tilt, 1.0)
        else:
            thrust = sp.thrust_norm if sp.thrust_norm is not None else 0.0
            if self.firmware and not self.is_px4 and self.params.value("ATC_ANGLE_BOOST", 0):
                thrust = angle_boost(thrust, quat.dcm_z(est.q_enu_flu)[2])
        if self.firmware and not self.is_px4:
            self._rates(est, self._ardupilot_input(est, sp, landed, dt), thrust, landed, dt)
            return
        if sp.q_enu_flu is None:
            self.q_enu_flu_sp = est.q_enu_flu
            self._rates(est, sp.w_flu_rad_s or (0.0, 0.0, 0.0), thrust, landed, dt)
            return
        self._attitude(est, sp.q_enu_flu, thrust, sp.yaw_rate_enu_rad_s, sp.w_flu_rad_s, landed, dt)

    def _ardupilot_input(self, est: Estimate, sp: AttitudeSetpoint, landed: bool, dt: float) -> Vec:
        """Firmware: the rate loop's setpoint from ArduCopter's attitude target, which a
        quaternion or a body-rate input steers (:mod:`.ardupilot_input`), relaxed to the
        attitude while landed."""
        if self._ap_target is None or landed:
            self._ap_target = AttitudeTarget.relaxed(est.q_enu_flu)
        w = sp.w_flu_rad_s or (0.0, 0.0, 0.0)
        args = (est.q_enu_flu, self.att_gains, self.input_shaping, dt)
        if sp.q_enu_flu is None:
            self._ap_target, w_sp = self._ap_target.rate_input(w, *args)
        else:
            self._ap_target, w_sp = self._ap_target.quaternion_input(sp.q_enu_flu, w, *args)
        self.q_enu_flu_sp = self._ap_target.q_target_enu_flu
        return w_sp

    def _attitude(
        self,
        est: Estimate,
        q_sp: Quat,
        thrust: float,
        yaw_ff: float | None,
        rates_ff: Vec | None,
        landed: bool,
        dt: float,
    ) -> None:
        self.q_enu_flu_sp = q_sp
        w_sp = rate_setpoint(est.q_enu_flu, q_sp, yaw_ff, self.att_gains)
        if rates_ff is not None:
            w_sp = (w_sp[0] + rates_ff[0], w_sp[1] + rates_ff[1], w_sp[2] + rates_ff[2])
        self._rates(est, w_sp, thrust, landed, dt)

    def _rates(self, est: Estimate, w_sp: Vec, thrust: float, landed: bool, dt: float) -> None:
        self.w_flu_sp_rad_s = w_sp
        on_ground = landed and thrust < self.hover_thrust
        torque = self.rate_ctrl.update(w_sp, est.w_flu_rad_s, dt, on_ground)
        self._allocate(torque, thrust)

    def _allocate(self, torque: Vec, thrust: float) -> None:
        u = min(max(thrust, 0.0), 1.0)
        self.thrust_norm_sp = u
        t_rotor, saturated = self.alloc.allocate(torque, u)
        self.saturated = saturated
        if self.firmware:
            t_rotor = [self.motor_force_fraction(x) for x in t_rotor]
            self._force_cmd = list(t_rotor)
        self.omega_rad_s = self.alloc.rotor_speeds(t_rotor).tolist()

    def motor_force_fraction(self, t_rotor: float) -> float:
        """Firmware: the force fraction a rotor gives for allocated thrust ``t_rotor``: the
        firmware's inversion of its curve (THR_MDL_FAC / MOT_THST_EXPO) through the
        simulated motor's own curve SIM_THR_CURVE (linear when the two agree)."""
        name = "THR_MDL_FAC" if self.is_px4 else "MOT_THST_EXPO"
        command = inverse_thrust_curve(t_rotor, self.params.value(name, 0.0))
        return thrust_curve(command, self.params.value("SIM_THR_CURVE", 0.0))

    def _idle(self) -> None:
        """Armed on the ground: motors at idle, loops reset."""
        self.reset_loops()
        self._att_cmd = None
        self._ap_target = None
        self.thrust_norm_sp = 0.0
        self.w_flu_sp_rad_s = (0.0, 0.0, 0.0)
        self._force_cmd = [0.0] * self.n
        self.omega_rad_s = [self.alloc.omega_min_rad_s] * self.n
