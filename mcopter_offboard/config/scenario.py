"""A simulation scenario: what happens to the vehicle, independent of which controller flies.

World frame ENU (x east, y north, z up), body frame FLU (x forward, y left, z up), SI units.
A scenario fixes the initial state, the reference trajectory, the disturbances (drag, an
additive aerodynamic acceleration profile, constant wind, Dryden turbulence), parameter
changes during the flight, the motor model and the sensor model. Loaded from YAML with
:func:`mcopter_offboard.config.load_scenario`; every bad value raises ``ConfigError``
naming the file, the key path and the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

from pydantic import Field, model_validator

from .trajectory import TrajectoryConfig
from .types import (
    MAX_CONTROL_RATE_HZ,
    MAX_RATE_HZ,
    AccelerationVec3,
    ControlRate,
    Duration,
    Frozen,
    Heading,
    NonNegative,
    PositionVec3,
    Positive,
    PositiveDuration,
    Rate,
    VelocityVec3,
    at_least,
)

__all__ = [
    "AccelerationProfile",
    "AccelerationStep",
    "AttitudeSensorConfig",
    "DisturbanceConfig",
    "DragConfig",
    "DrydenConfig",
    "GroundConfig",
    "ImuSensorConfig",
    "InitialStateConfig",
    "ParameterEvent",
    "PositionSensorConfig",
    "ScenarioConfig",
    "SensorsConfig",
    "SignalNoise",
    "Sinusoid",
]

_ZERO3 = (0.0, 0.0, 0.0)
#: Tolerance of the physics time grid when comparing a scheduled time with a step time [s].
TIME_TOLERANCE_S = 1e-9
#: Most sinusoids, steps or events of one scenario.
MAX_TERMS = 1000
#: Longest motor lag [s]: large rotors spin up in ~ 0.2 s.
MAX_MOTOR_TIME_CONSTANT_S = 2.0
#: Longest sensing delay [s]: a state 10 s old cannot close any loop.
MAX_LATENCY_S = 10.0

_SCALE = Annotated[
    Positive, at_least(0.01, "a change by more than a factor of 100 is another vehicle")
]
#: A speed [m/s], <= 100: above any multicopter's speed and the strongest surface winds.
_SPEED = Annotated[NonNegative, Field(le=100.0)]
_DRAG_LIN = Annotated[NonNegative, Field(le=1000.0)]
_DRAG_QUAD = Annotated[NonNegative, Field(le=100.0)]
_DRAG_ANG = Annotated[NonNegative, Field(le=100.0)]
_SIGMA_WIND = Annotated[NonNegative, Field(le=30.0)]
_LENGTH_SCALE_M = Annotated[
    Positive,
    Field(le=10_000.0),
    at_least(0.01, "turbulence below 1 cm scale does not move a multicopter"),
]
_ALTITUDE = Annotated[Positive, Field(le=10_000.0), at_least(1e-3, "below 1 mm is on the ground")]
_MOTOR_TAU = Annotated[NonNegative, Field(le=MAX_MOTOR_TIME_CONSTANT_S)]


def whole_multiple(physics_hz: float, control_hz: float) -> bool:
    """Whether one control period is a whole number (>= 1) of physics steps [Hz, Hz]."""
    ratio = physics_hz / control_hz
    return abs(ratio - round(ratio)) <= 1e-9 and round(ratio) >= 1


class InitialStateConfig(Frozen):
    """Where the flight starts. Airborne starts hover: rotors at the hover speed."""

    position_m: PositionVec3 = Field(
        default=_ZERO3,
        description="initial position, world ENU [m], each coordinate within 10 km (radio range)",
    )
    velocity_m_s: VelocityVec3 = Field(
        default=_ZERO3,
        description="initial velocity, world ENU [m/s], each component within 100 m/s "
        "(above any multicopter's speed record)",
    )
    yaw_rad: Heading = Field(
        default=0.0,
        description="heading, ENU (from east, CCW) [rad], within 2 pi either way "
        "(larger: degrees?)",
    )
    on_ground: bool | None = Field(
        default=None,
        description="True: at rest on the ground (z must be 0), rotors at omega_min; "
        "False: airborne, level, rotors at the hover speed; null: on the ground iff z = 0",
    )

    @model_validator(mode="after")
    def _consistent(self) -> InitialStateConfig:
        if self.on_ground and self.position_m[2] != 0.0:
            raise ValueError(f"on_ground needs position_m z = 0 (got {self.position_m[2]:g})")
        if self.starts_on_ground and any(v != 0.0 for v in self.velocity_m_s):
            raise ValueError("a start on the ground needs velocity_m_s = [0, 0, 0]")
        return self

    @property
    def starts_on_ground(self) -> bool:
        """Whether the flight starts at rest on the ground."""
        if self.on_ground is None:
            return self.position_m[2] == 0.0
        return self.on_ground


class Sinusoid(Frozen):
    """One term ``a(t) = amplitude * sin(2 pi frequency t + phase)``, world ENU."""

    amplitude_m_s2: AccelerationVec3 = Field(
        description="amplitude per ENU axis [m/s^2], each within 100 (10 g: no airframe "
        "survives more)"
    )
    frequency_hz: NonNegative = Field(
        le=1000.0,
        description="frequency f [Hz], <= 1000 (above any rigid-body or control bandwidth)",
    )
    phase_rad: Heading = Field(
        default=0.0,
        description="phase; pi/2 turns sin into cos [rad], within 2 pi either way (modulo a turn)",
    )


class AccelerationStep(Frozen):
    """One term ``a(t) = amplitude * [t >= t_s]``, world ENU."""

    t_s: Duration = Field(description="switch-on time [s], 0 .. 1 day (no flight lasts longer)")
    amplitude_m_s2: AccelerationVec3 = Field(
        description="step height per ENU axis [m/s^2], each within 100 (10 g)"
    )


class AccelerationProfile(Frozen):
    """Additive aerodynamic acceleration (sum of sinusoids plus steps), world ENU [m/s^2].

    It is added to the translational acceleration of the body independently of its mass
    (the paper's Fig. 3 disturbance is stated as an acceleration).
    """

    sinusoids: tuple[Sinusoid, ...] = Field(
        default=(), max_length=MAX_TERMS, description=f"sinusoidal terms, at most {MAX_TERMS}"
    )
    steps: tuple[AccelerationStep, ...] = Field(
        default=(), max_length=MAX_TERMS, description=f"step terms, at most {MAX_TERMS}"
    )

    def at(self, t_s: float) -> tuple[float, float, float]:
        """The acceleration (ax, ay, az) at time ``t_s``, world ENU [m/s^2]."""
        ax = ay = az = 0.0
        for term in self.sinusoids:
            s = math.sin(2.0 * math.pi * term.frequency_hz * t_s + term.phase_rad)
            ax += term.amplitude_m_s2[0] * s
            ay += term.amplitude_m_s2[1] * s
            az += term.amplitude_m_s2[2] * s
        for step in self.steps:
            if t_s >= step.t_s - TIME_TOLERANCE_S:
                ax += step.amplitude_m_s2[0]
                ay += step.amplitude_m_s2[1]
                az += step.amplitude_m_s2[2]
        return ax, ay, az

    @property
    def is_zero(self) -> bool:
        return not self.sinusoids and not self.steps


class DragConfig(Frozen):
    """Body drag on the airspeed ``u`` (body FLU): ``F = -(k_lin + k_quad |u|) * u`` per axis;
    and rotational drag on the body rates ``Omega`` (body FLU): ``T = -k_ang * Omega``."""

    linear_n_s_m: tuple[_DRAG_LIN, _DRAG_LIN, _DRAG_LIN] = Field(
        default=_ZERO3,
        description="k_lin per body FLU axis [N s/m], each <= 1000 (10 kN at 10 m/s: the "
        "weight of the heaviest multicopter)",
    )
    quadratic_n_s2_m2: tuple[_DRAG_QUAD, _DRAG_QUAD, _DRAG_QUAD] = Field(
        default=_ZERO3,
        description="k_quad per body FLU axis [N s^2/m^2], each <= 100 (10 kN at 10 m/s)",
    )

    angular_n_m_s_rad: tuple[_DRAG_ANG, _DRAG_ANG, _DRAG_ANG] = Field(
        default=_ZERO3,
        description="k_ang per body FLU axis [N m s/rad], each <= 100 (1 kN m at 10 rad/s); "
        "e.g. PX4 SIH's SIH_KDW, the rotors' momentum drag of ArduPilot SITL in yaw",
    )

    @property
    def is_zero(self) -> bool:
        """No force drag (the rotational drag is :attr:`angular_n_m_s_rad`)."""
        return not any(self.linear_n_s_m) and not any(self.quadratic_n_s2_m2)


class DrydenConfig(Frozen):
    """Dryden turbulence (MIL-F-8785C forms), seeded; axes u along the mean wind, w up.

    Give either ``intensity_m_s`` and ``length_scale_m`` explicitly, or
    ``wind_speed_6m_m_s`` (W20, the wind speed at 20 ft) and ``altitude_m`` to use the
    MIL-F-8785C low-altitude formulas. ``airspeed_m_s`` turns scale lengths into time
    constants T = L / V (Taylor's frozen turbulence); the mean wind speed is typical.
    """

    intensity_m_s: tuple[_SIGMA_WIND, _SIGMA_WIND, _SIGMA_WIND] | None = Field(
        default=None,
        description="sigma_u, sigma_v, sigma_w [m/s], each <= 30 (MIL-F-8785C's severe "
        "turbulence is ~ 7 m/s)",
    )
    length_scale_m: tuple[_LENGTH_SCALE_M, _LENGTH_SCALE_M, _LENGTH_SCALE_M] | None = Field(
        default=None,
        description="L_u, L_v, L_w [m], each 1 cm .. 10 km (MIL-F-8785C: at most 533 m low, "
        "762 m high)",
    )
    wind_speed_6m_m_s: _SPEED | None = Field(
        default=None,
        description="W20, mean wind speed at 6.1 m (20 ft) [m/s], <= 100 (above the "
        "strongest measured surface winds)",
    )
    altitude_m: _ALTITUDE | None = Field(
        default=None,
        description="altitude of the low-altitude formulas [m], 1 mm .. 10 km (the formulas "
        "clamp to 3 .. 305 m anyway)",
    )
    airspeed_m_s: Annotated[Positive, at_least(0.01, "T = L / V would exceed any flight")] = Field(
        default=5.0,
        le=100.0,
        description="V of T = L / V [m/s], 0.01 .. 100 (above any multicopter's airspeed)",
    )
    update_rate_hz: Rate = Field(
        default=100.0,
        description="the turbulence is advanced at this rate (at most the physics rate) and "
        "held in between [Hz], 0.01 .. 100 000 (the fastest physics rate)",
    )

    @model_validator(mode="after")
    def _one_form(self) -> DrydenConfig:
        explicit = self.intensity_m_s is not None or self.length_scale_m is not None
        mil = self.wind_speed_6m_m_s is not None or self.altitude_m is not None
        if explicit == mil:
            raise ValueError(
                "give either intensity_m_s + length_scale_m or wind_speed_6m_m_s + altitude_m"
            )
        if explicit and (self.intensity_m_s is None or self.length_scale_m is None):
            raise ValueError("intensity_m_s and length_scale_m go together")
        if mil and (self.wind_speed_6m_m_s is None or self.altitude_m is None):
            raise ValueError("wind_speed_6m_m_s and altitude_m go together")
        return self

    def resolved(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(sigma_u, sigma_v, sigma_w) [m/s] and (L_u, L_v, L_w) [m]."""
        if self.intensity_m_s is not None and self.length_scale_m is not None:
            return self.intensity_m_s, self.length_scale_m
        return mil_f_8785c_low_altitude(float(self.wind_speed_6m_m_s), float(self.altitude_m))


def mil_f_8785c_low_altitude(
    w20_m_s: float, altitude_m: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """MIL-F-8785C low-altitude (h < 1000 ft) intensities [m/s] and scale lengths [m].

    ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``,
    ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``, with h in feet (the formulas'
    own unit; converted here). h is clamped to [10 ft, 1000 ft] as the standard's tables are.
    """
    ft = 0.3048
    h_ft = min(max(altitude_m / ft, 10.0), 1000.0)
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20_m_s
    sigma_uv = sigma_w / base**0.4
    l_w = h_ft * ft
    l_uv = h_ft / base**1.2 * ft
    return (sigma_uv, sigma_uv, sigma_w), (l_uv, l_uv, l_w)


class DisturbanceConfig(Frozen):
    """Everything that pushes the vehicle besides its rotors and gravity."""

    drag: DragConfig = Field(default_factory=DragConfig, description="body drag")
    acceleration_enu: AccelerationProfile = Field(
        default_factory=AccelerationProfile, description="additive acceleration, world ENU"
    )
    wind_enu_m_s: VelocityVec3 = Field(
        default=_ZERO3,
        description="constant wind, world ENU [m/s]; acts through drag; each component "
        "within 100 m/s (above the strongest measured surface winds)",
    )
    turbulence: DrydenConfig | None = Field(
        default=None, description="Dryden turbulence added to the wind; acts through drag"
    )


class ParameterEvent(Frozen):
    """At ``t_s`` the mass and inertia become the nominal ones times the scales (not cumulative)."""

    t_s: Duration = Field(description="time of the change [s], 0 .. 1 day (no flight lasts longer)")
    mass_scale: _SCALE = Field(
        default=1.0,
        le=100.0,
        description="m = scale * nominal m, 0.01 .. 100 (a payload changes the mass by a "
        "factor, not by orders of magnitude)",
    )
    inertia_scale: _SCALE = Field(
        default=1.0, le=100.0, description="J = scale * nominal J, 0.01 .. 100 (as mass_scale)"
    )


class GroundConfig(Frozen):
    """Flat ground at z = 0 (world ENU)."""

    enabled: bool = Field(default=True, description="False: no ground at all (free fall tests)")
    crash_speed_m_s: Positive = Field(
        default=3.0,
        le=100.0,
        description="touch-down with a vertical speed above this is a crash [m/s], <= 100 "
        "(above any multicopter's speed)",
    )
    crash_tilt_deg: Positive = Field(
        default=45.0, le=180.0, description="touch-down with a tilt above this is a crash [deg]"
    )


#: Largest share of samples an estimator link may drop (above it nothing closes a loop).
MAX_DROP_FRACTION = 0.9
#: Longest correlation time of a Gauss-Markov error [s] (beyond it the error is a bias).
MAX_MARKOV_TAU_S = 3600.0


def _sigma(unit: str, le: float, what: str, why: str) -> Any:
    return Field(default=0.0, ge=0.0, le=le, description=f"{what} [{unit}], <= {le:g} ({why})")


def _tau() -> Any:
    return Field(
        default=1.0,
        gt=0.0,
        le=MAX_MARKOV_TAU_S,
        description="correlation time of the Gauss-Markov error [s], 0 .. 1 h (longer: a bias)",
    )


_Sigma = NonNegative
_Tau = Positive


@dataclass(frozen=True, slots=True)
class SignalNoise:
    """Error of one 3-axis signal, SI units (angles in rad): white N(0, ``white``^2) per
    sample, plus a first-order Gauss-Markov process of stationary 1-sigma ``markov`` and
    correlation time ``tau_s`` [s], plus a constant bias drawn per flight N(0, ``bias``^2)."""

    white: float
    markov: float
    tau_s: float
    bias: float

    def scaled(self, k: float) -> SignalNoise:
        """Every sigma times ``k`` (the correlation time unchanged)."""
        return SignalNoise(k * self.white, k * self.markov, self.tau_s, k * self.bias)


class _SensorBase(Frozen):
    #: (name, unit suffix, factor to SI) of the two signals: field ``<name>_sigma_<unit>``...
    _SIGNALS: ClassVar[tuple[tuple[str, str, float], tuple[str, str, float]]]

    rate_hz: Rate | None = Field(
        default=None,
        description="sample rate [Hz]; null: a sample at every poll; 0.01 .. 100 000 (the "
        "fastest physics rate)",
    )
    latency_s: NonNegative = Field(
        default=0.0,
        le=MAX_LATENCY_S,
        description="delay from sampling to delivery [s], <= 10 (a state that old closes no loop)",
    )
    jitter_s: NonNegative = Field(
        default=0.0,
        le=MAX_LATENCY_S,
        description="sample k is taken at k / rate_hz + U(0, jitter_s) [s]; below one period "
        "(samples stay in order); needs rate_hz",
    )
    drop_fraction: NonNegative = Field(
        default=0.0,
        le=MAX_DROP_FRACTION,
        description=f"probability that a sample is lost (never delivered), 0 .. "
        f"{MAX_DROP_FRACTION:g} (above it no loop closes)",
    )

    @model_validator(mode="after")
    def _timing(self) -> _SensorBase:
        if self.jitter_s > 0.0:
            if self.rate_hz is None:
                raise ValueError("jitter_s needs a rate_hz (samples at every poll have no jitter)")
            if self.jitter_s >= 1.0 / self.rate_hz:
                raise ValueError(
                    f"jitter_s ({self.jitter_s:g} s) must be below one period "
                    f"1 / rate_hz ({1.0 / self.rate_hz:g} s)"
                )
        return self

    @property
    def is_exact(self) -> bool:
        """Every sample at every poll, on time, unperturbed."""
        return (
            self.rate_hz is None
            and self.latency_s == 0.0
            and self.drop_fraction == 0.0
            and all(s == SignalNoise(0.0, 0.0, s.tau_s, 0.0) for s in self.signals())
        )

    def signals(self) -> tuple[SignalNoise, SignalNoise]:
        """The errors of the two signals of this kind, SI units (angles in rad)."""
        a, b = self._SIGNALS
        return self._signal(a), self._signal(b)

    def _signal(self, spec: tuple[str, str, float]) -> SignalNoise:
        name, unit, to_si = spec
        get = self.__getattribute__
        return SignalNoise(
            to_si * get(f"{name}_sigma_{unit}"),
            to_si * get(f"{name}_markov_sigma_{unit}"),
            get(f"{name}_markov_tau_s"),
            to_si * get(f"{name}_bias_sigma_{unit}"),
        )

    def scaled(self, noise: float, latency: float) -> dict:
        """This section as a dict with every sigma times ``noise`` and the latency times
        ``latency`` (validate it to use it)."""
        out = self.model_dump()
        for key in out:
            if "sigma" in key:
                out[key] *= noise
        out["latency_s"] *= latency
        return out


class PositionSensorConfig(_SensorBase):
    """Position and velocity, world ENU (what LOCAL_POSITION_NED / ODOMETRY report).

    Each error per axis: white + Gauss-Markov + a bias drawn per flight."""

    _SIGNALS: ClassVar = (("position", "m", 1.0), ("velocity", "m_s", 1.0))
    position_sigma_m: _Sigma = _sigma("m", 100.0, "white 1-sigma per axis", "no GNSS fix")
    position_markov_sigma_m: _Sigma = _sigma(
        "m", 100.0, "Gauss-Markov stationary 1-sigma per axis", "no GNSS fix"
    )
    position_markov_tau_s: _Tau = _tau()
    position_bias_sigma_m: _Sigma = _sigma(
        "m", 100.0, "1-sigma of the per-flight bias per axis", "no GNSS fix"
    )
    velocity_sigma_m_s: _Sigma = _sigma("m/s", 100.0, "white 1-sigma per axis", "any speed")
    velocity_markov_sigma_m_s: _Sigma = _sigma(
        "m/s", 100.0, "Gauss-Markov stationary 1-sigma per axis", "any speed"
    )
    velocity_markov_tau_s: _Tau = _tau()
    velocity_bias_sigma_m_s: _Sigma = _sigma(
        "m/s", 100.0, "1-sigma of the per-flight bias per axis", "any speed"
    )


class AttitudeSensorConfig(_SensorBase):
    """Attitude and body rates (what ATTITUDE_QUATERNION reports).

    The attitude error is a small body-frame rotation vector; the rate error (gyro bias
    included) per body axis; each white + Gauss-Markov + a bias drawn per flight."""

    _SIGNALS: ClassVar = (("attitude", "deg", math.pi / 180.0), ("rate", "rad_s", 1.0))
    attitude_sigma_deg: _Sigma = _sigma("deg", 180.0, "white 1-sigma per axis", "no attitude")
    attitude_markov_sigma_deg: _Sigma = _sigma(
        "deg", 180.0, "Gauss-Markov stationary 1-sigma per axis", "no attitude"
    )
    attitude_markov_tau_s: _Tau = _tau()
    attitude_bias_sigma_deg: _Sigma = _sigma(
        "deg", 180.0, "1-sigma of the per-flight bias per axis", "no attitude"
    )
    rate_sigma_rad_s: _Sigma = _sigma("rad/s", 100.0, "white 1-sigma per axis", "any body rate")
    rate_markov_sigma_rad_s: _Sigma = _sigma(
        "rad/s", 100.0, "Gauss-Markov stationary 1-sigma per axis", "any body rate"
    )
    rate_markov_tau_s: _Tau = _tau()
    rate_bias_sigma_rad_s: _Sigma = _sigma(
        "rad/s", 100.0, "1-sigma of the per-flight gyro bias per axis", "any body rate"
    )


class ImuSensorConfig(_SensorBase):
    """Accelerometer (specific force) and gyroscope, body FLU (what HIGHRES_IMU reports)."""

    _SIGNALS: ClassVar = (("accel", "m_s2", 1.0), ("gyro", "rad_s", 1.0))
    accel_sigma_m_s2: _Sigma = _sigma("m/s^2", 1000.0, "white 1-sigma per axis", "100 g")
    accel_markov_sigma_m_s2: _Sigma = _sigma(
        "m/s^2", 1000.0, "Gauss-Markov stationary 1-sigma per axis", "100 g"
    )
    accel_markov_tau_s: _Tau = _tau()
    accel_bias_sigma_m_s2: _Sigma = _sigma(
        "m/s^2", 1000.0, "1-sigma of the per-flight bias per axis", "100 g"
    )
    gyro_sigma_rad_s: _Sigma = _sigma("rad/s", 100.0, "white 1-sigma per axis", "any body rate")
    gyro_markov_sigma_rad_s: _Sigma = _sigma(
        "rad/s", 100.0, "Gauss-Markov stationary 1-sigma per axis", "any body rate"
    )
    gyro_markov_tau_s: _Tau = _tau()
    gyro_bias_sigma_rad_s: _Sigma = _sigma(
        "rad/s", 100.0, "1-sigma of the per-flight bias per axis", "any body rate"
    )


class SensorsConfig(Frozen):
    """What the vehicle reports; by default exact and instantaneous at every poll."""

    position: PositionSensorConfig = Field(
        default_factory=PositionSensorConfig, description="position and velocity, world ENU"
    )
    attitude: AttitudeSensorConfig = Field(
        default_factory=AttitudeSensorConfig, description="attitude and body rates"
    )
    imu: ImuSensorConfig = Field(
        default_factory=ImuSensorConfig, description="specific force and body rates, body FLU"
    )

    def scaled(self, noise: float, latency: float) -> SensorsConfig:
        """Every sigma times ``noise`` and every latency times ``latency`` (validated: a
        result beyond a bound raises ``pydantic.ValidationError``)."""
        if noise == 1.0 and latency == 1.0:
            return self
        return SensorsConfig.model_validate(
            {k: getattr(self, k).scaled(noise, latency) for k in ("position", "attitude", "imu")}
        )


class ScenarioConfig(Frozen):
    """One simulated flight: initial state, reference, disturbances, events, motors, sensors."""

    name: str = Field(max_length=200, description="label used in logs and figures")
    description: str = Field(default="", max_length=10_000, description="free text")
    duration_s: PositiveDuration = Field(
        description="length of the flight [s], 1 ms .. 1 day (beyond any multicopter's endurance)"
    )
    physics_rate_hz: Annotated[
        Positive, at_least(1.0, "an RK4 step longer than 1 s resolves no multicopter dynamics")
    ] = Field(
        default=1000.0,
        le=MAX_RATE_HZ,
        description="RK4 step rate [Hz], 1 .. 100 000 (a finer step resolves nothing more "
        "and a day's flight would take weeks)",
    )
    controller_rate_hz: ControlRate = Field(
        default=250.0,
        description=f"control loop rate [Hz], 1 .. {MAX_CONTROL_RATE_HZ:g} (no "
        "autopilot link or loop runs faster)",
    )
    initial: InitialStateConfig = Field(
        default_factory=InitialStateConfig, description="initial state of the vehicle"
    )
    trajectory: TrajectoryConfig = Field(description="reference the controller tracks")
    disturbances: DisturbanceConfig = Field(
        default_factory=DisturbanceConfig, description="drag, wind, turbulence, aero acceleration"
    )
    events: tuple[ParameterEvent, ...] = Field(
        default=(), max_length=MAX_TERMS, description=f"parameter changes, at most {MAX_TERMS}"
    )
    motor_time_constant_s: _MOTOR_TAU | None = Field(
        default=None,
        description="overrides the vehicle's motor lag tau [s]; 0 = ideal; <= 2 s (large "
        "rotors spin up in ~ 0.2 s)",
    )
    ground: GroundConfig = Field(
        default_factory=GroundConfig, description="ground at z = 0 and crash limits"
    )
    sensors: SensorsConfig = Field(
        default_factory=SensorsConfig, description="rates, latency, noise of what is reported"
    )

    @model_validator(mode="after")
    def _consistent(self) -> ScenarioConfig:
        if not whole_multiple(self.physics_rate_hz, self.controller_rate_hz):
            raise ValueError(
                f"physics_rate_hz ({self.physics_rate_hz:g}) must be a whole multiple of "
                f"controller_rate_hz ({self.controller_rate_hz:g})"
            )
        times = [e.t_s for e in self.events]
        if times != sorted(times):
            raise ValueError("events must be in time order")
        z0 = self.initial.position_m[2]
        if self.ground.enabled and not self.initial.starts_on_ground and z0 <= 0.0:
            raise ValueError(
                f"initial.position_m z = {z0:g}: below the ground (an airborne start needs z > 0)"
            )
        return self

    @property
    def steps_per_control(self) -> int:
        """Physics steps per controller period."""
        return round(self.physics_rate_hz / self.controller_rate_hz)
