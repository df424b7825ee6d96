"""The additive aerodynamic acceleration profile, world ENU [m/s^2], as a function of time.

``a(t) = sum_k A_k sin(2 pi f_k t + phi_k) + sum_j B_j [t >= t_j]`` (per ENU axis), from
:class:`mcopter_offboard.config.scenario.AccelerationProfile`, evaluated with ``math`` so
that one vehicle and a batch see bit-identical values. The paper's scenario is
``a_x = 0.5 sin(2 pi 0.25 t) + 0.5 [t >= 6]``, ``a_y = 0.5 cos(2 pi 0.2 t)``,
``a_z = 0.3 sin(2 pi 0.5 t)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mcopter_offboard.config.scenario import TIME_TOLERANCE_S, AccelerationProfile

Vec3f = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class AeroAcceleration:
    """Compiled profile: sinusoids (2 pi f [rad/s], phase [rad], amplitude) and steps."""

    sinusoids: tuple[tuple[float, float, float, float, float], ...] = ()
    steps: tuple[tuple[float, float, float, float], ...] = ()

    @classmethod
    def from_config(cls, cfg: AccelerationProfile) -> AeroAcceleration:
        return cls(
            sinusoids=tuple(
                (2.0 * math.pi * s.frequency_hz, s.phase_rad, *s.amplitude_m_s2)
                for s in cfg.sinusoids
            ),
            steps=tuple((s.t_s - TIME_TOLERANCE_S, *s.amplitude_m_s2) for s in cfg.steps),
        )

    def at(self, t_s: float) -> Vec3f:
        """Acceleration at ``t_s`` [s], world ENU [m/s^2] (steps on from their time on)."""
        sx, sy, sz = self.sinusoids_at(t_s)
        bx, by, bz = self.steps_at(t_s)
        return sx + bx, sy + by, sz + bz

    def sinusoids_at(self, t_s: float) -> Vec3f:
        """The sum of the sinusoidal terms at ``t_s``."""
        ax = ay = az = 0.0
        for omega, phase, bx, by, bz in self.sinusoids:
            s = math.sin(omega * t_s + phase)
            ax += bx * s
            ay += by * s
            az += bz * s
        return ax, ay, az

    def steps_at(self, t_s: float) -> Vec3f:
        """The sum of the step terms switched on at ``t_s``.

        The plant evaluates it once per physics step, at the step's start: a step switches
        on at the first physics step starting at or after its time (exact for times on the
        physics grid; RK4 never straddles the jump).
        """
        ax = ay = az = 0.0
        for t_on, bx, by, bz in self.steps:
            if t_s >= t_on:
                ax += bx
                ay += by
                az += bz
        return ax, ay, az
