"""Flat ground at z = 0 (world ENU): resting, lift-off, touch-down and crash.

Applied after each RK4 step, on floats (one vehicle) or arrays (a batch), with the same
``ops`` as :mod:`mcopter_sim.dynamics`. Rules, per vehicle:

- Landed and the step would lift it (new z > 0) and not crashed: it takes off.
- Landed otherwise: the rigid body stays exactly where it rested (v = 0, Omega = 0); the
  rotors keep spinning up or down. The ground thus takes any net downward force, and
  friction holds it horizontally.
- Airborne and the step ends below z = 0: touch-down. It is a crash if the vertical speed
  exceeds ``crash_speed_m_s`` or the tilt (angle between body z and world z) exceeds
  ``crash_tilt_deg``. Either way it comes to rest at z = 0 with v = 0, Omega = 0; a soft
  touch-down settles level (its heading kept), a crash keeps its attitude. A crashed
  vehicle never takes off again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mcopter_offboard.config.scenario import GroundConfig

from .dynamics import PlantOps, Scalar, State
from .state import N_RIGID


@dataclass(frozen=True, slots=True)
class Ground:
    """Ground parameters; ``enabled`` False means no ground at all."""

    enabled: bool = True
    crash_speed_m_s: float = 3.0
    cos_crash_tilt: float = math.cos(math.radians(45.0))

    @classmethod
    def from_config(cls, cfg: GroundConfig) -> Ground:
        return cls(
            enabled=cfg.enabled,
            crash_speed_m_s=cfg.crash_speed_m_s,
            cos_crash_tilt=math.cos(math.radians(cfg.crash_tilt_deg)),
        )

    def contact(
        self, y_prev: State, y_new: State, landed: Scalar, crashed: Scalar, ops: PlantOps
    ) -> tuple[State, Scalar, Scalar]:
        """Apply the rules above: returns (state, landed, crashed) after the step."""
        pz = y_new[2]
        below = pz < 0.0
        if not self.enabled or not ops.any(landed | below):
            return y_new, landed, crashed
        touch = ops.not_(landed) & below
        vz, qw, qx, qy, qz = y_new[5], y_new[6], y_new[7], y_new[8], y_new[9]
        cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
        hard = touch & ((-vz > self.crash_speed_m_s) | (cos_tilt < self.cos_crash_tilt))
        crashed = crashed | hard
        rest = landed & (crashed | (pz <= 0.0))
        # level attitude with the same heading (twist of q about world z)
        norm = ops.sqrt(qw * qw + qz * qz)
        safe = ops.where(norm > 0.0, norm, 1.0)
        settled = (qw / safe, 0.0, 0.0, qz / safe)
        attitude = tuple(
            ops.where(hard, q, q_level) for q, q_level in zip(y_new[6:10], settled, strict=True)
        )
        touched = (y_new[0], y_new[1], 0.0, 0.0, 0.0, 0.0, *attitude, 0.0, 0.0, 0.0)
        rigid = tuple(
            ops.where(rest, prev, ops.where(touch, down, new))
            for prev, down, new in zip(y_prev[:N_RIGID], touched, y_new[:N_RIGID], strict=True)
        )
        return ops.replace(y_new, 0, rigid), rest | touch, crashed
