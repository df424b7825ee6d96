"""Controller gains (paper sec. 4) and loop settings, from the vehicle YAML."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from .baseline_gains import PIDGains, SE3Gains, default_pid_gains, default_se3_gains
from .types import (
    MAX_ACCELERATION_M_S2,
    MAX_CONTROL_RATE_HZ,
    MAX_POLE_RAD_S,
    ControlRate,
    Frozen,
    Gain1Vec3,
    NonNegative,
    NonNegativeGain1,
    NonNegativeGain2Vec3,
    Positive,
)

#: Why a gain is bounded (see :mod:`.types`).
_POLE = "a pole beyond 1e5 rad/s has no discrete-time realisation"
#: Bound on a super-twisting sqrt gain (k2 ~ 2 sqrt(alpha), alpha ~ pole^2: k2 ~ pole).
_K2 = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_POLE_RAD_S)]
#: Bound on a super-twisting integral gain (alpha ~ pole^2).
_ALPHA = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_POLE_RAD_S**2)]
#: Bound on a boundary layer: a body-rate error of 100 rad/s or speed error of 100 m/s.
_PHI = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=100.0)]


class EstimatorGains(Frozen):
    """Adaptive estimator of d/dt log(R_d), eqs. (49)-(52) (see docs/derivation.md)."""

    enabled: bool = Field(default=True, description="False: the no-estimator ablation")
    order: int = Field(default=1, ge=0, le=3, description="N, truncation of the Kronecker series")
    gamma1: NonNegative = Field(
        le=MAX_POLE_RAD_S**2,
        description=f"adaptation gain of D_l, eq. (52) [1/s^2], <= 1e10 ({_POLE})",
    )
    gamma2: NonNegative = Field(
        le=1e6,
        description="adaptation gain of C_l, eq. (52) [1/rad^2], <= 1e6 (10^8 times the "
        "paper's 0.02 ... its bounded |B2_hat| saturates at once beyond)",
    )
    alpha1: NonNegativeGain1 = Field(
        description=f"linear robust term of eq. (50) [1/s], <= 1e5 ({_POLE})"
    )
    alpha2: NonNegative = Field(
        le=100.0,
        description="sign robust term of eq. (50) [rad/s], <= 100 (above any multicopter's "
        "body rate)",
    )
    b2_bound: NonNegative = Field(
        default=0.25,
        lt=0.5,
        description="projection bound on |B2_hat|_F (through the C_l), below 1/2 so that "
        "(1/2 I - B2_hat) of the pseudo-control stays invertible",
    )


class LinearGains(Frozen):
    """The ablation where the super-twisting term of eq. (56) is a linear PI term."""

    k_rotation: Gain1Vec3 = Field(
        description=f"proportional gain on z_2, rotation [1/s] (> 0, <= 1e5: {_POLE})"
    )
    k_translation: Gain1Vec3 = Field(
        description=f"proportional gain on z_2', translation [1/s] (> 0, <= 1e5: {_POLE})"
    )
    ki_rotation: NonNegativeGain2Vec3 = Field(
        description="integral gain on z_2, rotation [1/s^2]; 0 = no integral term; <= 1e10 "
        f"({_POLE})"
    )
    ki_translation: NonNegativeGain2Vec3 = Field(
        description="integral gain on z_2', translation [1/s^2]; 0 = no integral term; "
        f"<= 1e10 ({_POLE})"
    )


Discretisation = Literal["explicit", "implicit", "semi_implicit"]
#: Bound on an implicit super-twisting horizon: 1 s (a loop that plans over more is not fast).
_HORIZON = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=1.0)]


class SensingDesign(Frozen):
    """The law on sampled, delayed, noisy state (docs/derivation.md, "The law on real
    sensing"); every default is off, i.e. the paper's law as before."""

    predictor_velocity_rad_s: NonNegativeGain1 = Field(
        default=0.0,
        description="L_v: predict position and velocity between samples from the commanded "
        "acceleration and correct each new sample by 1 - exp(-L_v age) of the velocity "
        f"innovation [rad/s]; 0 = off (the samples as given); <= 1e5 ({_POLE})",
    )
    predictor_position_rad_s: NonNegativeGain1 = Field(
        default=2.0,
        description="L_p: the same correction rate for the position innovation [rad/s] "
        f"(used when L_v > 0); <= 1e5 ({_POLE})",
    )
    predict_attitude: bool = Field(
        default=False,
        description="rotate a held attitude sample on at its measured body rates",
    )
    command_filter_rad_s: NonNegativeGain1 = Field(
        default=0.0,
        description="wn of the second-order SO(3) filter of R_d [rad/s]; 0 = off; keep "
        f"wn / rate_hz < 1 (discrete stability); <= 1e5 ({_POLE})",
    )
    command_filter_damping: Positive = Field(
        default=1.0, le=10.0, description="zeta of the R_d filter [-], <= 10 (overdamped)"
    )
    command_filter_feedforward: bool = Field(
        default=False,
        description="use the filter's rate of R_d as the feed-forward of Omega_sd (instead "
        "of the estimator's)",
    )
    discretization_rotation: Discretisation = Field(
        default="explicit",
        description="super-twisting step of the rotational block: explicit (with its "
        "boundary layer), implicit or semi_implicit (control/sta_discrete.py)",
    )
    discretization_translation: Discretisation = Field(
        default="explicit", description="the same for the translational block"
    )
    horizon_rotation_s: _HORIZON = Field(
        default=0.0,
        description="tau of the implicit rotational step [s]; 0 = one loop period; <= 1",
    )
    horizon_translation_s: _HORIZON = Field(
        default=0.0,
        description="tau of the implicit translational step [s]; 0 = one loop period; <= 1",
    )
    yaw_torque_from_yaw: bool = Field(
        default=False,
        description="body-z torque from the yaw axis only: the world-frame roll and pitch "
        "accelerations are not projected onto body z (at a tilt theta they ask theta of "
        "themselves of the weak yaw torque)",
    )
    horizon_yaw_s: _HORIZON = Field(
        default=0.0,
        description="tau of the implicit rotational step on the yaw axis [s] (a lagged "
        "rotor's yaw torque is mostly its reaction torque); 0 = horizon_rotation_s; <= 1",
    )


class MotorSTAGains(Frozen):
    """Block control + super-twisting gains: the pseudo-control V_d and eq. (56).

    Rotation gains act on the world-frame axes of the attitude error (x, y, z ENU), the
    translation gains on the ENU axes. Super-twisting per axis:
    ``k2 |z|^(1/2) sign(z) + nu``, ``nu' = alpha sign(z)``.
    """

    k1_rotation: Gain1Vec3 = Field(
        description=f"k_1R, attitude error gain [1/s] (> 0, <= 1e5: {_POLE})"
    )
    k1_translation: Gain1Vec3 = Field(
        description=f"k_1T, position error gain [1/s] (> 0, <= 1e5: {_POLE})"
    )
    k2_rotation: tuple[_K2, _K2, _K2] = Field(
        description="k_2R, super-twisting sqrt term [rad^1/2 s^-3/2] (> 0, <= 1e5: k_2 ~ "
        f"2 sqrt(alpha) ~ a pole; {_POLE})"
    )
    k2_translation: tuple[_K2, _K2, _K2] = Field(
        description="k_2T, super-twisting sqrt term [m^1/2 s^-3/2] (> 0, <= 1e5: as k_2R)"
    )
    alpha_rotation: tuple[_ALPHA, _ALPHA, _ALPHA] = Field(
        description="alpha_R, super-twisting integral [rad/s^3]; 0 = no integral term; "
        f"<= 1e10 (alpha ~ a pole squared; {_POLE})"
    )
    alpha_translation: tuple[_ALPHA, _ALPHA, _ALPHA] = Field(
        description="alpha_T, super-twisting integral [m/s^3]; 0 = no integral term; "
        "<= 1e10 (as alpha_R)"
    )
    boundary_layer_rotation: tuple[_PHI, _PHI, _PHI] = Field(
        default=(0.0, 0.0, 0.0),
        description="phi_R: below |z_2| < phi the super-twisting is its secant (linear) "
        "[rad/s]; 0 = the exact algorithm; <= 100 (above any multicopter's body rate)",
    )
    boundary_layer_translation: tuple[_PHI, _PHI, _PHI] = Field(
        default=(0.0, 0.0, 0.0),
        description="phi_T: the same for z_2' [m/s]; 0 = the exact algorithm; <= 100 (above "
        "any multicopter's speed)",
    )
    integral_limit_rotation: Positive = Field(
        default=100.0,
        le=1e5,
        description="bound on each super-twisting integral, rotation [rad/s^2], <= 1e5 "
        "(1000 x what the paper's rotors produce)",
    )
    integral_limit_translation: Positive = Field(
        default=6.0,
        le=MAX_ACCELERATION_M_S2,
        description="bound on each super-twisting integral, translation [m/s^2], <= 100 "
        "(10 g: no airframe survives more)",
    )
    max_tilt_deg: Positive = Field(
        default=45.0, lt=90.0, description="bound on the tilt of the desired attitude R_d [deg]"
    )
    position_filter_rad_s: NonNegativeGain1 = Field(
        default=0.0,
        description="L of the velocity-aided position filter p_hat' = v + L (p - p_hat) "
        f"[rad/s]; 0 = use the measured position as it is; <= 1e5 ({_POLE})",
    )
    twisting: Literal["super", "linear"] = Field(
        default="super", description="linear: the ablation with a linear PI term in eq. (56)"
    )
    linear: LinearGains | None = Field(
        default=None, description="gains of twisting: linear (required then)"
    )
    estimator: EstimatorGains = Field(description="adaptive estimator settings")
    moment_point: Literal["centre_of_mass", "world_origin"] = Field(
        default="centre_of_mass",
        description="where the twists of the motor form take their moments: the vehicle's "
        "centre of mass, or the world origin as printed (docs/derivation.md, Moment point)",
    )
    sensing: SensingDesign = Field(
        default_factory=SensingDesign, description="additions for real sensing (all off)"
    )

    @model_validator(mode="after")
    def _linear_needs_gains(self) -> MotorSTAGains:
        if self.twisting == "linear" and self.linear is None:
            raise ValueError("twisting: linear needs the linear: gains")
        return self

    def ablation(self, name: str) -> MotorSTAGains:
        """The gains of an ablation of the law, one switch changed (:data:`ABLATIONS`)."""
        if name not in ABLATIONS:
            raise ValueError(f"unknown ablation {name!r} ({', '.join(ABLATIONS)})")
        data = self.model_dump()
        for path, value in ABLATIONS[name]:
            *outer, key = path.split(".")
            node = data
            for part in outer:
                node = node[part]
            node[key] = value
        return MotorSTAGains.model_validate(data)


#: Ablation name -> the switches it sets (dotted paths in MotorSTAGains).
ABLATIONS: dict[str, tuple[tuple[str, object], ...]] = {
    "no_estimator": (("estimator.enabled", False),),
    "linear": (("twisting", "linear"),),
    "world_origin": (("moment_point", "world_origin"),),
    "no_predictor": (
        ("sensing.predictor_velocity_rad_s", 0.0),
        ("sensing.predict_attitude", False),
    ),
    "explicit": (
        ("sensing.discretization_rotation", "explicit"),
        ("sensing.discretization_translation", "explicit"),
    ),
    "no_command_filter": (("sensing.command_filter_rad_s", 0.0),),
    "yaw_coupled": (("sensing.yaw_torque_from_yaw", False),),
}


class ControllerConfig(Frozen):
    """Which law runs, at what rate, with which gains."""

    rate_hz: ControlRate = Field(
        default=250.0,
        description=f"control loop rate [Hz], 1 .. {MAX_CONTROL_RATE_HZ:g} (slower cannot hold "
        "a multicopter; no autopilot link or loop runs faster)",
    )
    motor_sta: MotorSTAGains = Field(description="gains of the paper's law")
    se3: SE3Gains = Field(default_factory=default_se3_gains, description="SE(3) baseline")
    pid: PIDGains = Field(default_factory=default_pid_gains, description="PX4-style cascade")
