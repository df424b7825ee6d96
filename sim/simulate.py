"""The small simulate loop: a rotor-speed policy at the control rate closing the loop.

``policy(t_s, state, measurements) -> omega_cmd (n,)`` is called every control period with
the true state and the measurements the sensor model delivered since the last call; the
command is held (zero-order hold) over the period's physics steps. With a ``stage``
(``stage(plant, held) -> omega_cmd``, e.g. :class:`mcopter_sim.autopilot.stage.CascadeStage`)
the policy returns whatever the stage follows and the stage gives the rotor speeds at
every physics step. Everything is logged at the control rate.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .plant import Plant, whole_steps
from .sensors import Measurement, SensorModel
from .state import RigidBodyState

Policy = Callable[[float, RigidBodyState, Sequence[Measurement]], Any]
#: between the policy and the rotors, every physics step: (plant, held command) -> omega
Stage = Callable[[Plant, Any], Sequence[float]]


@dataclass(frozen=True, slots=True)
class SimLog:
    """Time series at the control rate: ``t_s`` (K,), ``p_enu``/``v_enu``/``w_flu`` (K, 3),
    ``q_enu_flu`` (K, 4), ``omega_rad_s``/``cmd_rad_s`` (K, n); row k is the state at
    ``t_s[k]`` and the rotor command then issued (with a stage: its first physics step's).
    ``landed``/``crashed`` (K,) bool."""

    t_s: np.ndarray
    p_enu: np.ndarray
    v_enu: np.ndarray
    q_enu_flu: np.ndarray
    w_flu: np.ndarray
    omega_rad_s: np.ndarray
    cmd_rad_s: np.ndarray
    landed: np.ndarray
    crashed: np.ndarray


def simulate(
    plant: Plant,
    policy: Policy,
    duration_s: float,
    *,
    control_rate_hz: float,
    sensors: SensorModel | None = None,
    stage: Stage | None = None,
) -> SimLog:
    """Fly ``plant`` for ``duration_s`` under ``policy`` at ``control_rate_hz``.

    The physics rate must be a whole multiple of the control rate. Sensors (default exact)
    are polled every physics step; ``stage`` (default none: the policy's output is the
    rotor command) runs at every physics step.
    """
    substeps = whole_steps(1.0 / control_rate_hz, plant.dt_s)
    if substeps < 1:
        raise ValueError("control rate above the physics rate")
    n_ticks = whole_steps(duration_s, substeps * plant.dt_s)
    sensors = sensors or SensorModel()
    rows: list[tuple] = []
    inbox: list[Measurement] = sensors.poll(plant.t_s, plant)
    for _ in range(n_ticks):
        s = plant.state
        held = policy(plant.t_s, s, inbox)
        cmd = np.asarray(held if stage is None else stage(plant, held), dtype=float)
        rows.append((plant.t_s, s, cmd, plant.landed, plant.crashed))
        inbox = []
        for i in range(substeps):
            if stage is not None and i > 0:
                cmd = np.asarray(stage(plant, held), dtype=float)
            plant.step(cmd)
            inbox.extend(sensors.poll(plant.t_s, plant))
    states = [r[1] for r in rows]
    return SimLog(
        t_s=np.array([r[0] for r in rows]),
        p_enu=np.array([s.p_enu for s in states]),
        v_enu=np.array([s.v_enu for s in states]),
        q_enu_flu=np.array([s.q_enu_flu for s in states]),
        w_flu=np.array([s.w_flu for s in states]),
        omega_rad_s=np.array([s.omega_rad_s for s in states]),
        cmd_rad_s=np.array([r[2] for r in rows]),
        landed=np.array([r[3] for r in rows], dtype=bool),
        crashed=np.array([r[4] for r in rows], dtype=bool),
    )
