"""The paper's law (sec. 4): block control + super-twisting + adaptive estimator, in motors.

One step, world ENU, body FLU, SI units (equation -> function map in docs/derivation.md):

1. translational block (dual parts): ``z1'`` the translation of ``M_e = M_r ~M`` in the
   moment point of ``moment_point`` (``t_r - t`` about the centre of mass, ``t_r - R_e t``
   about the world origin, :mod:`.motor_form`), pseudo-control
   ``Omega'_sd = t_r' + k1T z1'`` (the dual part of V_d),
   sliding variable ``z2' = Omega'_sd - v`` and eq. (56)
   ``U_F = d/dt Omega'_sd - F' + STA_T(z2')`` with the exact feed-forward
   ``d/dt Omega'_sd = t_r'' + k1T (t_r' - v)`` and ``F' = -g e3`` (:meth:`_translation`);
2. R_d and the collective thrust from ``m^-1 R_d F_prop ~R_d = U_F`` and the yaw of eq. (48)
   (:mod:`.reference`), the reference motor ``M_r = T(t_r) R_d`` (eq. 48);
3. tracking error ``M_r = T(t_r) R_d``, ``M_e = M_r ~M`` and ``z1 = log M_e`` formed with
   the algebra (:func:`.motor_form.error_motor`); its rotation part
   (``= S{log(R_d ~R_s)}`` about either point) drives the rotational block;
4. the adaptive estimator of d/dt log R_d (eqs. 49-52, :mod:`.estimator`);
5. rotational pseudo-control ``Omega_sd = (B2_hat - I/2)^-1 (-f_hat - k1R z1)``, which solves
   ``z1' = -k1R z1`` for the model ``z1' = B2 Omega + f - Omega/2``; its time derivative
   from the estimator's own dynamics; ``z2 = Omega_sd - Omega_S`` and eq. (56)
   ``U_T = Omega_sd' - F_R + STA_R(z2)``; ``T_prop`` is what makes the rotation part of
   ``F + U`` of eq. (47) equal ``F_R + U_T`` (:meth:`_torque`);
6. allocation to the rotors (:mod:`.allocation`), attitude first.

Rotation bivectors are the algebra's coefficients in world axes: the angular velocity
bivector is ``S{Omega_S} = -omega``. ``moment_point: centre_of_mass`` (the default) moves
the moment point of V_S from the world origin to the vehicle's centre of mass
(``V_C = ~T V_S T``): every ``t_S x`` term of V_d, F, U and of the final equation
``U_F - I_m U_T x t_S`` then vanishes identically, and the closed loop no longer depends on
where the world origin is. ``world_origin`` keeps the printed moments: the translational
super-twisting acts on the transported sliding twist ``T (z2 | z2') ~T`` (with the last
step's rotational ``z2`` and STA term) and is transported back (docs/derivation.md, "Moment
point").

Additions to the paper (docs/derivation.md), the first two off with their gain at 0: a
boundary layer in the super-twisting terms, a velocity-aided filter of the measured
position, a tilt bound on R_d and bounds on the super-twisting integrals. The
``sensing`` switches (all off by default; docs/derivation.md, "The law on real sensing"):
the inter-sample predictor of position and velocity from the commanded acceleration and of
a held attitude from its rates (:mod:`.predictor`), the SO(3) filter of R_d
(:mod:`.command_filter`) and the implicit / semi-implicit super-twisting steps
(:mod:`.sta_discrete`).

The controller's memory is one immutable :class:`LawState`; :meth:`MotorSTAController.reset`
restores the initial one and :meth:`MotorSTAController.step` is a pure function of it.
The law is written once (:class:`MotorSTALaw`) on components (:mod:`.ops`): the single
controller steps one vehicle's floats, :func:`batch_motor_sta` N vehicles' arrays, each
member its own gains, nominal vehicle and law state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.algebra import Motor
from mcopter_offboard.config import ControllerConfig, VehicleConfig
from mcopter_offboard.config.gains import MotorSTAGains
from mcopter_offboard.model import (
    ModelParams,
    cross,
    gyro_torque,
    mat_t_vec,
    mat_vec,
    quat_to_matrix,
)

from .allocation import Allocator, BatchAllocator
from .batch import BatchLawController, Inputs, Outputs, inputs_of, setpoint_of
from .command_filter import FilteredAttitude, filter_attitude
from .estimator import (
    EstimatorCoeffs,
    EstimatorOutput,
    EstimatorState,
    estimator_step,
    initial_estimator,
)
from .interface import Reference, Setpoint, VehicleState
from .motor_form import error_motor, from_origin, transport
from .ops import FLOATS, Ops, Scalar, stack_members
from .predictor import TranslationPrediction, hold_age, predict_attitude, predict_translation
from .reference import desired_attitude, limit_tilt, rotor_of
from .sta import linear_pi, super_twisting
from .sta_discrete import discrete_super_twisting

__all__ = [
    "Diagnostics",
    "LawState",
    "MotorSTAController",
    "MotorSTALaw",
    "batch_motor_sta",
    "check_finite",
]

Vec = tuple[Scalar, Scalar, Scalar]
Quat = tuple[Scalar, Scalar, Scalar, Scalar]
_ZERO: Vec = (0.0, 0.0, 0.0)
#: Longest integration step, in nominal periods (a longer gap is integrated as this) [-].
MAX_STEP_PERIODS = 4.0


@dataclass(frozen=True, slots=True)
class LawState:
    """Everything the law remembers between steps (components: floats, or (N,) arrays).

    ``nu_rotation``/``nu_translation`` the super-twisting integrals [rad/s^2], [m/s^2];
    ``estimator`` the state of eqs. (49)-(52); ``rotor_speeds`` the last command [rad/s]
    (the paper's rotors follow it instantly), used for T_gyro; ``q_prev`` the last
    measured quaternion (its sign is kept continuous: R and -R are one rotation but not
    one Kronecker feature of eq. 51);
    ``p_hat``/``v_prev`` the position filter's estimate [m] and the last velocity [m/s],
    ``p_sample``/``sample_age_s`` the last position sample it corrected with [m] and the
    time since [s];
    ``t_prev_s`` the time stamp of the last state [s] (the integration step is measured);
    ``prediction`` the inter-sample predictor and ``accel_cmd`` the acceleration [m/s^2]
    the last command asks for (world; ``sensing.predictor_velocity_rad_s``);
    ``att_sample``/``att_age_s`` the last attitude sample and its age [s]
    (``sensing.predict_attitude``); ``attitude_filter`` the R_d filter
    (``sensing.command_filter_rad_s``); ``q_d_prev`` the last R_d and ``z2_r_prev``,
    ``sta_r_prev`` the last rotational sliding variable and STA term (the motor form's
    translational part is formed with them, see :meth:`MotorSTALaw._translation`).
    """

    nu_rotation: Vec
    nu_translation: Vec
    estimator: EstimatorState
    rotor_speeds: tuple[Scalar, ...]
    q_prev: Quat | None = None
    p_hat: Vec | None = None
    p_sample: Vec | None = None
    sample_age_s: Scalar = 0.0
    v_prev: Vec | None = None
    t_prev_s: float | None = None
    prediction: TranslationPrediction | None = None
    accel_cmd: Vec | None = None
    att_sample: Quat | None = None
    att_age_s: Scalar = 0.0
    attitude_filter: FilteredAttitude | None = None
    q_d_prev: Quat | None = None
    z2_r_prev: Vec | None = None
    sta_r_prev: Vec | None = None


@dataclass(frozen=True, slots=True)
class Diagnostics:
    """Internal signals of the last step (world axes; rotation parts as bivector coefficients).

    ``z1`` (6,) tracking error (rotation, translation [m]), ``z2`` (6,) sliding variables
    ([rad/s], [m/s]), ``omega_sd`` (3,) rotational pseudo-control [rad/s], ``u_f`` (3,)
    translational pseudo-control U_F [m/s^2], ``xi_hat`` (3,) the estimate of
    S{d/dt log R_d} [rad/s] and ``estimator_error`` (3,) its g~ [rad] (zeros without
    estimator), ``nu_translation`` (3,) the translational super-twisting integral [m/s^2],
    ``thrust_request_n`` [N] and ``torque_request_nm`` (3,) [N m] what the law asked of the
    allocation (before saturation).
    """

    z1: tuple[Scalar, ...]
    z2: tuple[Scalar, ...]
    omega_sd: Vec
    u_f: Vec
    xi_hat: Vec
    estimator_error: Vec
    nu_translation: Vec
    thrust_request_n: Scalar
    torque_request_nm: Vec


def check_finite(x: Inputs, state: VehicleState, ref: Reference) -> None:
    """Raise ValueError naming the first non-finite field of the state (``x`` its
    components, :func:`~.batch.inputs_of`) or the reference."""
    total = (
        x.t_s
        + sum(x.p)
        + sum(x.v)
        + sum(x.q)
        + sum(x.w)
        + sum(ref.p_enu.tolist())
        + sum(ref.v_enu.tolist())
        + sum(ref.a_enu.tolist())
        + float(ref.yaw_rad)
        + float(ref.yaw_rate_rad_s)
    )
    if not math.isfinite(total):  # some field is non-finite (or the sum overflowed)
        for owner, kind, names in (
            (state, "state", _STATE_FIELDS),
            (ref, "reference", _REF_FIELDS),
        ):
            for name in names:
                values = np.atleast_1d(np.asarray(getattr(owner, name), dtype=float))
                if not np.all(np.isfinite(values)):
                    raise ValueError(f"motor_sta: non-finite {kind}.{name} = {values.tolist()}")
    qw, qx, qy, qz = x.q
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if not 0.5 < n < 2.0:
        raise ValueError(f"motor_sta: state.q_enu_flu is not a rotation (norm {n:.6g})")


_STATE_FIELDS = ("t_s", "p_enu", "v_enu", "q_enu_flu", "w_flu")
_REF_FIELDS = ("p_enu", "v_enu", "a_enu", "yaw_rad", "yaw_rate_rad_s")


@dataclass(frozen=True, slots=True)
class _Constants:
    """The numbers of one member's gains and loop (floats; stacked: (N,) arrays)."""

    dt: float
    max_dt: float
    k1_rotation: Vec
    k1_translation: Vec
    max_tilt_rad: float
    min_up: float
    position_filter: float
    twist_rotation: tuple[Vec, ...]
    twist_translation: tuple[Vec, ...]
    integral_limit_rotation: float
    integral_limit_translation: float
    omega_hover: float
    omega_min: float
    predictor_velocity: float
    predictor_position: float
    filter_wn: float
    filter_zeta: float
    horizon_rotation: Vec
    horizon_translation: Vec


def _constants(vehicle: VehicleConfig, g: MotorSTAGains, rate_hz: float) -> _Constants:
    if g.twisting == "super":
        twist_r = (g.k2_rotation, g.alpha_rotation, g.boundary_layer_rotation)
        twist_t = (g.k2_translation, g.alpha_translation, g.boundary_layer_translation)
    else:
        lin = g.linear
        assert lin is not None  # the config validator requires it
        twist_r = (lin.k_rotation, lin.ki_rotation)
        twist_t = (lin.k_translation, lin.ki_translation)
    dt = 1.0 / float(rate_hz)
    h_r = float(g.sensing.horizon_rotation_s) or dt
    h_t = float(g.sensing.horizon_translation_s) or dt
    return _Constants(
        dt=dt,
        max_dt=MAX_STEP_PERIODS * dt,
        k1_rotation=g.k1_rotation,
        k1_translation=g.k1_translation,
        max_tilt_rad=math.radians(g.max_tilt_deg),
        min_up=0.2 * vehicle.gravity_m_s2,
        position_filter=float(g.position_filter_rad_s),
        twist_rotation=twist_r,
        twist_translation=twist_t,
        integral_limit_rotation=g.integral_limit_rotation,
        integral_limit_translation=g.integral_limit_translation,
        omega_hover=vehicle.omega_hover_rad_s,
        omega_min=vehicle.omega_min_rad_s,
        predictor_velocity=float(g.sensing.predictor_velocity_rad_s),
        predictor_position=float(g.sensing.predictor_position_rad_s),
        filter_wn=float(g.sensing.command_filter_rad_s),
        filter_zeta=float(g.sensing.command_filter_damping),
        horizon_rotation=(h_r, h_r, float(g.sensing.horizon_yaw_s) or h_r),
        horizon_translation=(h_t, h_t, h_t),
    )


def _same(kind: str, values: Sequence[object]) -> object:
    """The one value every member shares; ValueError if they differ."""
    if len(set(values)) != 1:
        raise ValueError(
            f"motor_sta batch: members differ in {kind} ({sorted(map(str, set(values)))})"
        )
    return values[0]


class MotorSTALaw:
    """The paper's law for one or N members, written once on components (:mod:`.ops`).

    ``vehicles``, ``gains``, ``rates_hz``: one entry per member (nominal parameters, the
    ``controller.motor_sta`` section, the nominal loop rate [Hz]); the members share the
    structure of the law (twisting kind, estimator on or off and its order, rotor count).
    ``ops``: :data:`~.ops.FLOATS` for one member, :data:`~.ops.ARRAYS` for a batch.
    The estimator, the super-twisting integrals and the position filter are integrated over
    the measured step between state stamps (as PX4's controllers use their measured dt: a
    skipped or late sample is integrated over its real length), ``1 / rate_hz`` on the first
    step, clipped to ``[0, MAX_STEP_PERIODS / rate_hz]`` so that a gap cannot wind them up.
    """

    name = "motor_sta"

    def __init__(
        self,
        vehicles: Sequence[VehicleConfig],
        gains: Sequence[MotorSTAGains],
        rates_hz: Sequence[float],
        ops: Ops = FLOATS,
    ) -> None:
        if not len(vehicles) == len(gains) == len(rates_hz) >= 1:
            raise ValueError("motor_sta: give one vehicle, gains and rate per member (>= 1)")
        self.ops = ops
        self.members = len(vehicles)
        self._super = _same("twisting", [g.twisting for g in gains]) == "super"
        self._estimate_on = bool(_same("estimator.enabled", [g.estimator.enabled for g in gains]))
        self._order = int(_same("estimator.order", [g.estimator.order for g in gains]))  # type: ignore[call-overload]
        self.n_rotors = int(_same("rotor count", [v.n_rotors for v in vehicles]))  # type: ignore[call-overload]
        sensing = [g.sensing for g in gains]
        self._predict = bool(_same("predictor", [d.predictor_velocity_rad_s > 0 for d in sensing]))
        self._predict_attitude = bool(
            _same("predict_attitude", [d.predict_attitude for d in sensing])
        )
        self._filter = bool(_same("command filter", [d.command_filter_rad_s > 0 for d in sensing]))
        self._yaw_from_yaw = bool(
            _same("yaw_torque_from_yaw", [d.yaw_torque_from_yaw for d in sensing])
        )
        self._filter_ff = self._filter and bool(
            _same("command_filter_feedforward", [d.command_filter_feedforward for d in sensing])
        )
        self._discretization = (
            str(_same("discretization_rotation", [d.discretization_rotation for d in sensing])),
            str(
                _same("discretization_translation", [d.discretization_translation for d in sensing])
            ),
        )
        self._moment = str(_same("moment_point", [g.moment_point for g in gains]))
        self.c = stack_members(
            [_constants(*m) for m in zip(vehicles, gains, rates_hz, strict=True)]
        )
        self.params = stack_members([ModelParams.from_vehicle(v) for v in vehicles])
        self.estimator_gains = EstimatorCoeffs.of([g.estimator for g in gains])
        self.allocator = Allocator(vehicles[0]) if ops is FLOATS else BatchAllocator(vehicles)
        self._zero = 0.0 if ops is FLOATS else np.zeros(self.members)

    def initial(self) -> LawState:
        """The law state before the first step: zero integrals and estimates, hover speeds."""
        z = self._zero
        return LawState(
            nu_rotation=(z, z, z),
            nu_translation=(z, z, z),
            estimator=initial_estimator(self._order, None if self.ops is FLOATS else self.members),
            rotor_speeds=(self.c.omega_hover + z,) * self.n_rotors,
        )

    def idle_speeds(self) -> Scalar:
        """The minimum rotor speed [rad/s] of each member."""
        return self.c.omega_min

    # -- one step -----------------------------------------------------------------------

    def advance(
        self, law: LawState, x: Inputs, ref: Reference
    ) -> tuple[Outputs, LawState, Diagnostics]:
        """Pure step on components: the outputs, the next law state and the diagnostics."""
        ops, c = self.ops, self.c
        t_s = x.t_s
        dt = self._step_length(law.t_prev_s, t_s)
        z = self._zero
        prediction = None
        if self._predict:  # p, v predicted between samples from the commanded acceleration
            accel = law.accel_cmd if law.accel_cmd is not None else (z, z, z)
            prediction = predict_translation(
                law.prediction, x.p, x.v, accel, dt, c.predictor_velocity,
                c.predictor_position, ops,
            )  # fmt: skip
            p, v, p_sample, sample_age = prediction.p_hat, prediction.v_hat, x.p, z
        else:
            v = x.v
            p, p_sample, sample_age = self._filter_position(law, x.p, v, dt)
        w_b = x.w
        q_in, att_age = x.q, law.att_age_s
        if self._predict_attitude:  # a held attitude sample rotated on at its rates
            att_age = hold_age(law.att_sample, x.q, law.att_age_s, dt, ops)
            q_in = predict_attitude(x.q, w_b, att_age, ops)
        q = _continuous(law.q_prev, q_in, ops)
        rot = quat_to_matrix(q)
        omega = mat_vec(rot, w_b)
        w_s = (-omega[0], -omega[1], -omega[2])  # S{Omega_S}, world

        # 1-2. translational block, then R_d and sum F_i from m^-1 R_d F_prop ~R_d = U_F
        u_f, z1_t, z2_t, nu_t = self._translation(law, q, p, v, ref, dt)
        a_lim = limit_tilt(u_f, c.max_tilt_rad, c.min_up, ops)
        q_d = desired_attitude(a_lim, float(ref.yaw_rad), ops)  # eq. (48) + final equation
        filt = None
        if self._filter:  # R_d smoothed on SO(3), with its rate
            filt = filter_attitude(law.attitude_filter, q_d, dt, c.filter_wn, c.filter_zeta, ops)
            q_d = filt.q
        mass = self.params.mass_kg
        thrust = mass * ops.sqrt(a_lim[0] ** 2 + a_lim[1] ** 2 + a_lim[2] ** 2)
        # 3. tracking error M_e = M_r ~M, z1 = log(M_e) (six components, control/motor_form.py):
        # its rotation part is log(R_d ~R_s) about either moment point
        z1_r = error_motor(q_d, ref.p_enu.tolist(), q, p, self._moment, ops).log_components()[:3]
        R_d = rotor_of(q_d, ops)
        R_s = rotor_of(q, ops)
        # 4-5. estimator (eqs. 49-52), rotational pseudo-control, super-twisting (eq. 56)
        est, est_state = self._estimate(law.estimator, R_d, R_s, q, w_s, dt)
        xi = _xi_hat(est)
        if filt is not None and self._filter_ff:  # S{d/dt log R_d} = -omega_f / 2, B2 = 0
            xi = (-0.5 * filt.omega[0], -0.5 * filt.omega[1], -0.5 * filt.omega[2])
            w_sd, w_sd_dot = self._omega_sd_rate(z1_r, w_s, xi)
        else:
            w_sd, w_sd_dot = self._omega_sd(est, z1_r, w_s, xi)
        z2_r = (w_sd[0] - w_s[0], w_sd[1] - w_s[1], w_sd[2] - w_s[2])
        sta_r, nu_r = self._twist(z2_r, law.nu_rotation, dt, rotation=True)  # eq. (56)
        # Omega_S' = F_R + U_T = Omega_sd' + STA(z2), i.e. omega' = -(Omega_sd' + STA)
        alpha_w = (
            -(w_sd_dot[0] + sta_r[0]),
            -(w_sd_dot[1] + sta_r[1]),
            -(w_sd_dot[2] + sta_r[2]),
        )
        alpha_b = mat_t_vec(rot, alpha_w)
        if self._yaw_from_yaw:  # body z: the yaw row alone, not the tilt x roll/pitch terms
            alpha_b = (alpha_b[0], alpha_b[1], rot[2][2] * alpha_w[2])
        torque = self._torque(alpha_b, w_b, law.rotor_speeds)  # final equation
        # 6. allocation and the rotor commands
        _, speeds, thrust_out, torque_out, saturated = self.allocator.parts(thrust, torque)

        est_err = _ZERO if est is None else est.error
        # body-rate feed-forward: the rate of R_d (2 xi = -omega_d), in the desired body frame
        w_ff = mat_t_vec(quat_to_matrix(q_d), (-2.0 * xi[0], -2.0 * xi[1], -2.0 * xi[2]))
        out = Outputs(speeds, thrust_out, torque_out, q_d, w_ff, saturated, thrust)
        accel_cmd = None
        if self._predict:  # what this command asks of the vehicle: thrust along R_s e3, -g, -nu_T
            f_m = thrust / mass
            grav = self.params.gravity_m_s2
            accel_cmd = (
                f_m * rot[0][2] - nu_t[0],
                f_m * rot[1][2] - nu_t[1],
                f_m * rot[2][2] - grav - nu_t[2],
            )
        nxt = LawState(
            nu_rotation=nu_r,
            nu_translation=nu_t,
            estimator=est_state,
            rotor_speeds=tuple(speeds),
            q_prev=q,
            p_hat=p if ops.any(c.position_filter > 0.0) and not self._predict else None,
            p_sample=p_sample,
            sample_age_s=sample_age,
            v_prev=v,
            t_prev_s=t_s,
            prediction=prediction,
            accel_cmd=accel_cmd,
            att_sample=x.q if self._predict_attitude else None,
            att_age_s=att_age,
            attitude_filter=filt,
            q_d_prev=q_d,
            z2_r_prev=z2_r,
            sta_r_prev=sta_r,
        )
        diag = Diagnostics(
            z1=(*z1_r, *z1_t),
            z2=(*z2_r, *z2_t),
            omega_sd=w_sd,
            u_f=u_f,
            xi_hat=xi,
            estimator_error=est_err,
            nu_translation=nu_t,
            thrust_request_n=thrust,
            torque_request_nm=torque,
        )
        return out, nxt, diag

    # -- blocks ---------------------------------------------------------------------------

    def _step_length(self, t_prev_s: float | None, t_s: float) -> Scalar:
        """The integration step [s]: the measured stamp difference, clipped."""
        if t_prev_s is None:
            return self.c.dt
        return self.ops.minimum(max(t_s - t_prev_s, 0.0), self.c.max_dt)

    def _filter_position(
        self, law: LawState, p: Vec, v: Vec, dt: Scalar
    ) -> tuple[Vec, Vec, Scalar]:
        """Velocity-aided position: ``(p_hat, p_sample, sample_age_s)`` of the next state.

        Every step predicts ``p_hat += dt (v_prev + v) / 2``; a new position sample (``p``
        differs from the last one: a held 30 Hz sample repeats bit for bit) corrects it by
        ``(1 - exp(-L age)) (p - p_pred)``, ``age`` the time since the previous sample, so
        the correction is L per second whatever the sample rate, and with exact state the
        filter returns ``p``. L = 0: no filter, ``p`` itself.
        """
        ops, lp = self.ops, self.c.position_filter
        on = lp > 0.0
        if not ops.any(on) or law.p_hat is None or law.v_prev is None:
            return p, p, self._zero
        ph, vp, ps = law.p_hat, law.v_prev, law.p_sample
        assert ps is not None
        pred = (
            ph[0] + dt * 0.5 * (vp[0] + v[0]),
            ph[1] + dt * 0.5 * (vp[1] + v[1]),
            ph[2] + dt * 0.5 * (vp[2] + v[2]),
        )
        age = law.sample_age_s + dt
        held = (p[0] == ps[0]) & (p[1] == ps[1]) & (p[2] == ps[2])  # predict only
        k = ops.where(held, 0.0, 1.0 - ops.exp(-lp * age))
        fresh = (
            ops.where(on, pred[0] + k * (p[0] - pred[0]), p[0]),
            ops.where(on, pred[1] + k * (p[1] - pred[1]), p[1]),
            ops.where(on, pred[2] + k * (p[2] - pred[2]), p[2]),
        )
        return fresh, p, ops.where(on & held, age, 0.0)

    def _twist(self, s: Vec, nu: Vec, dt: Scalar, *, rotation: bool) -> tuple[Vec, Vec]:
        """Eq. (56) on one block: super-twisting (or the linear ablation) of ``s``."""
        c = self.c
        gains = c.twist_rotation if rotation else c.twist_translation
        limit = c.integral_limit_rotation if rotation else c.integral_limit_translation
        if self._super:
            k2, alpha, phi = gains
            kind = self._discretization[0 if rotation else 1]
            if kind == "explicit":
                return super_twisting(s, nu, k2, alpha, dt, limit, phi, self.ops)
            tau = c.horizon_rotation if rotation else c.horizon_translation
            return discrete_super_twisting(s, nu, k2, alpha, dt, limit, tau, kind, self.ops)  # type: ignore[arg-type]
        k, ki = gains
        return linear_pi(s, nu, k, ki, dt, limit, self.ops)

    def _translation(
        self, law: LawState, q: Quat, p: Vec, v: Vec, ref: Reference, dt: Scalar
    ) -> tuple[Vec, Vec, Vec, Vec]:
        """U_F (world, gravity included) [m/s^2], z1' [m], z2' [m/s], next integral.

        The motor form (control/motor_form.py): ``z1'`` is the translation ``d`` of
        ``M_e = M_r ~M = T(d) R_e`` in the chosen moment point: ``t_r - t`` about the centre
        of mass (for any R_d), ``t_r - R_e t`` about the world origin with R_d of the last
        step (this step's R_d is solved from U_F; the first step uses R_s);
        ``z2' = Omega'_sd - v`` about the centre of mass. About the world origin the STA
        acts on the transported ``z2_O = T (z2 | z2') ~T`` with the last rotational ``z2``
        and STA term, and its result is transported back with the transport's rate
        (:func:`.motor_form.from_origin`).
        """
        ops = self.ops
        k1 = self.c.k1_translation
        pr, vr, ar = ref.p_enu.tolist(), ref.v_enu.tolist(), ref.a_enu.tolist()
        if self._moment == "world_origin":  # t_r - R_e t, R_e with the last step's R_d
            q_d = law.q_d_prev if law.q_d_prev is not None else q
            z1 = ops.bivector(error_motor(q_d, pr, q, p, self._moment, ops).translation())
        else:  # the translation of M_e about the centre of mass is t_r - t for any R_d
            z1 = (pr[0] - p[0], pr[1] - p[1], pr[2] - p[2])
        z2 = (  # Omega'_sd - v with Omega'_sd = t_r' + k1T z1'
            vr[0] + k1[0] * z1[0] - v[0],
            vr[1] + k1[1] * z1[1] - v[1],
            vr[2] + k1[2] * z1[2] - v[2],
        )
        nu = law.nu_translation
        if self._moment == "world_origin":
            zero = (self._zero,) * 3
            z2_r = law.z2_r_prev if law.z2_r_prev is not None else zero
            sta_r = law.sta_r_prev if law.sta_r_prev is not None else zero
            z2_o = transport((*z2_r, *z2), p)
            sta_o, nu_next = self._twist(z2_o[3:], nu, dt, rotation=False)
            sta = from_origin((*sta_r, *sta_o), (*z2_r, *z2), p, v)[3:]
        else:
            sta, nu_next = self._twist(z2, nu, dt, rotation=False)
        grav = self.params.gravity_m_s2
        u_f = (  # eq. (56), dual part: d/dt Omega'_sd - F' + STA, F' = -g e3
            ar[0] + k1[0] * (vr[0] - v[0]) + sta[0],
            ar[1] + k1[1] * (vr[1] - v[1]) + sta[1],
            ar[2] + k1[2] * (vr[2] - v[2]) + grav + sta[2],
        )
        return u_f, z1, z2, nu_next

    def _estimate(
        self, est: EstimatorState, R_d: Motor, R_s: Motor, q: Quat, w_s: Vec, dt: Scalar
    ) -> tuple[EstimatorOutput | None, EstimatorState]:
        """Eqs. (49)-(52) driven by R_d and the vehicle's rotor R_s and Omega_S."""
        if not self._estimate_on:
            return None, est
        ops = self.ops
        half_w = ops.motor((0.0, 0.5 * w_s[0], 0.5 * w_s[1], 0.5 * w_s[2], 0.0, 0.0, 0.0, 0.0))
        r_dot = ops.coeffs(half_w * R_s)[:4]  # R_s' = 1/2 Omega_S R_s (eq. 41, rotor part)
        r = (q[0], -q[1], -q[2], -q[3])
        return estimator_step(est, self.estimator_gains, R_d, r, r_dot, w_s, dt, ops)

    def _omega_sd(
        self, est: EstimatorOutput | None, z1: Sequence[Scalar], w_s: Vec, xi: Vec
    ) -> tuple[Vec, Vec]:
        """Omega_sd and its time derivative (bivector coefficients, world) [rad/s, rad/s^2].

        ``Omega_sd = -A^-1 (f + k1R z1)`` with ``A = B2 - I/2``; its derivative
        ``-A^-1 (A' Omega_sd + f' + k1R z1')`` with ``z1' = xi - Omega / 2``, ``xi`` the
        estimate ``B2 Omega + f`` of :func:`_xi_hat` (the estimator's model of the error
        dynamics).
        """
        k1 = self.c.k1_rotation
        z = (z1[0], z1[1], z1[2])
        if est is None:  # no estimator: f = 0, B2 = 0
            w_sd = (2.0 * k1[0] * z[0], 2.0 * k1[1] * z[1], 2.0 * k1[2] * z[2])
            return w_sd, (-k1[0] * w_s[0], -k1[1] * w_s[1], -k1[2] * w_s[2])
        b2 = est.B2
        f = est.f
        a_inv = _inv3(
            (
                (b2[0][0] - 0.5, b2[0][1], b2[0][2]),
                (b2[1][0], b2[1][1] - 0.5, b2[1][2]),
                (b2[2][0], b2[2][1], b2[2][2] - 0.5),
            )
        )
        gv = (f[0] + k1[0] * z[0], f[1] + k1[1] * z[1], f[2] + k1[2] * z[2])
        w_sd = _neg(mat_vec(a_inv, gv))
        z1_dot = (xi[0] - 0.5 * w_s[0], xi[1] - 0.5 * w_s[1], xi[2] - 0.5 * w_s[2])
        ad = mat_vec(est.B2_dot, w_sd)
        fd = est.f_dot
        rhs = (
            ad[0] + fd[0] + k1[0] * z1_dot[0],
            ad[1] + fd[1] + k1[1] * z1_dot[1],
            ad[2] + fd[2] + k1[2] * z1_dot[2],
        )
        return w_sd, _neg(mat_vec(a_inv, rhs))

    def _omega_sd_rate(self, z1: Sequence[Scalar], w_s: Vec, xi: Vec) -> tuple[Vec, Vec]:
        """Omega_sd = 2 xi + 2 k1R z1 (the solve with B2 = 0, f = xi the command filter's
        rate of R_d) and its derivative ``2 k1R z1'``, ``z1' = xi - Omega / 2`` (the filter's
        acceleration is not fed forward: it jumps with every step of the raw R_d)."""
        k1 = self.c.k1_rotation
        w_sd = tuple(2.0 * xi[i] + 2.0 * k1[i] * z1[i] for i in range(3))
        w_sd_dot = tuple(2.0 * k1[i] * (xi[i] - 0.5 * w_s[i]) for i in range(3))
        return w_sd, w_sd_dot  # type: ignore[return-value]

    def _torque(self, alpha_b: Vec, w_b: Vec, rotor_speeds: Sequence[Scalar]) -> Vec:
        """T_prop = J alpha + Omega x J Omega + T_gyro: cancels the drift F_R of eq. (47)."""
        j = self.params.inertia
        jw = mat_vec(j, w_b)
        ja = mat_vec(j, alpha_b)
        cor = cross(w_b, jw)
        gyro = gyro_torque(self.params, w_b, rotor_speeds)
        return (ja[0] + cor[0] + gyro[0], ja[1] + cor[1] + gyro[1], ja[2] + cor[2] + gyro[2])


class MotorSTAController(MotorSTALaw):
    """The paper's law on the :class:`~mcopter_offboard.control.interface.Controller` protocol
    for one vehicle (floats).

    ``vehicle`` nominal parameters (the law is not told of later mass changes), ``gains``
    the ``controller.motor_sta`` section, ``rate_hz`` the nominal loop rate.
    """

    def __init__(self, vehicle: VehicleConfig, gains: MotorSTAGains, rate_hz: float) -> None:
        super().__init__([vehicle], [gains], [rate_hz])
        self.vehicle = vehicle
        self.gains = gains
        self.dt = self.c.dt
        self.state = self.initial()
        self._diagnostics: Diagnostics | None = None

    @classmethod
    def from_config(
        cls, vehicle: VehicleConfig, controller: ControllerConfig
    ) -> MotorSTAController:
        """The law with the gains and rate of a vehicle file's ``controller`` section."""
        return cls(vehicle, controller.motor_sta, controller.rate_hz)

    def reset(self) -> None:
        """Forget the integrals, the estimates, the filters and the last command."""
        self.state = self.initial()
        self._diagnostics = None

    def diagnostics(self) -> Diagnostics | None:
        """Internal signals of the last step (None before the first)."""
        return self._diagnostics

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        """One control step; ValueError on a non-finite state or reference."""
        x = inputs_of(state)
        check_finite(x, state, ref)
        out, self.state, self._diagnostics = self.advance(self.state, x, ref)
        return setpoint_of(out)

    def step(
        self, law: LawState, state: VehicleState, ref: Reference
    ) -> tuple[Setpoint, LawState, Diagnostics]:
        """Pure step: the setpoint, the next law state and the diagnostics."""
        out, nxt, diag = self.advance(law, inputs_of(state), ref)
        return setpoint_of(out), nxt, diag


def batch_motor_sta(
    name: str,
    vehicles: Sequence[VehicleConfig],
    gains: Sequence[MotorSTAGains],
    rates_hz: Sequence[float],
) -> BatchLawController:
    """N members of the law (one vehicle, gains and rate each) as a batch controller."""
    return BatchLawController(
        name, len(vehicles), lambda ops: MotorSTALaw(vehicles, gains, rates_hz, ops)
    )


def _xi_hat(est: EstimatorOutput | None) -> Vec:
    """The estimate ``B2 Omega_S + f`` of S{d/dt log R_d} [rad/s] (zero without estimator)."""
    return _ZERO if est is None else est.xi


def _neg(v: Sequence[Scalar]) -> Vec:
    return (-v[0], -v[1], -v[2])


def _inv3(m: Sequence[Sequence[Scalar]]) -> tuple[Vec, Vec, Vec]:
    """Inverse of a 3x3 matrix (rows) by cofactors; m is kept well conditioned by the
    estimator's projection (|B2| <= b2_bound < 1/2 makes |det(B2 - I/2)| >= (1/2 - b)^3)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    k = 1.0 / (a * A + b * B + c * C)
    return (
        (A * k, (c * h - b * i) * k, (b * f - c * e) * k),
        (B * k, (a * i - c * g) * k, (c * d - a * f) * k),
        (C * k, (b * g - a * h) * k, (a * e - b * d) * k),
    )


def _continuous(q_prev: Quat | None, q_in: Sequence[Scalar], ops: Ops) -> Quat:
    """The unit quaternion of ``q_in`` with the sign closest to ``q_prev``."""
    w, x, y, z = q_in
    n = ops.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    if q_prev is None:
        return (w, x, y, z)
    flip = w * q_prev[0] + x * q_prev[1] + y * q_prev[2] + z * q_prev[3] < 0
    s = ops.where(flip, -1.0, 1.0)
    return (s * w, s * x, s * y, s * z)
