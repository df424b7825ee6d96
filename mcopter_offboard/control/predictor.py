"""Inter-sample prediction of the state the law is handed: position, velocity and attitude.

An autopilot streams position + velocity at 30 Hz and attitude + rates at 100-250 Hz; the
harness and the MAVLink client hold the last sample until the next (it repeats bit for bit).
Instead of holding it, the law predicts between samples (world ENU, body FLU, SI units;
components as :mod:`.ops`):

- :func:`predict_translation`: ``v_hat' = a``, ``p_hat' = v_hat`` with the acceleration the
  law itself commanded, ``a = (sum F_i / m) R_s e3 - g e3 - nu_T`` (nominal mass, the
  measured attitude, and ``-nu_T``, the translational super-twisting integral, as the estimate
  of the disturbance it cancels); a new sample (any component differs from the last) corrects
  the prediction by ``(1 - exp(-L age))`` of the innovation, ``L_v`` for the velocity,
  ``L_p`` for the position, ``age`` the time since the previous sample: the correction is L
  per second whatever the sample rate. ``L_v = 0``: no prediction (the sample as given).
- :func:`predict_attitude`: ``q_hat = q_s exp(w_s age / 2)`` (body rates ``w_s`` of the same
  sample, ``age`` the time since it arrived, :func:`hold_age`), the rotation over the hold at
  the measured rate.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..frames import quat_product as quat_multiply
from .ops import Ops, Scalar

__all__ = [
    "TranslationPrediction",
    "hold_age",
    "predict_attitude",
    "predict_translation",
    "quat_multiply",
]

Vec = tuple[Scalar, Scalar, Scalar]
Quat = tuple[Scalar, Scalar, Scalar, Scalar]


@dataclass(frozen=True, slots=True)
class TranslationPrediction:
    """The predictor's memory: estimates ``p_hat`` [m], ``v_hat`` [m/s], the last samples
    ``p_sample``, ``v_sample`` and the time since the last new one ``age_s`` [s]."""

    p_hat: Vec
    v_hat: Vec
    p_sample: Vec
    v_sample: Vec
    age_s: Scalar


def _is_new(a: tuple[Scalar, ...], b: tuple[Scalar, ...], ops: Ops) -> Scalar:
    """Whether the sample ``a`` differs from the previous ``b`` in any component."""
    same = a[0] == b[0]
    for x, y in zip(a[1:], b[1:], strict=True):
        same = same & (x == y)
    return ops.where(same, False, True)


def hold_age(
    prev: tuple[Scalar, ...] | None, sample: tuple[Scalar, ...], age_s: Scalar, dt: Scalar, ops: Ops
) -> Scalar:
    """The time since ``sample`` arrived [s]: 0 when it differs from ``prev``, else
    ``age_s + dt``."""
    if prev is None:
        return 0.0 * dt
    return ops.where(_is_new(sample, prev, ops), 0.0, age_s + dt)


def predict_translation(
    prev: TranslationPrediction | None,
    p: Vec,
    v: Vec,
    accel: Vec,
    dt: Scalar,
    l_velocity: Scalar,
    l_position: Scalar,
    ops: Ops,
) -> TranslationPrediction:
    """One step: the estimate at this instant from the held samples ``p``, ``v`` and the
    acceleration ``accel`` [m/s^2] commanded over the last step (module docstring)."""
    if prev is None:
        return TranslationPrediction(p, v, p, v, 0.0 * dt)
    on = l_velocity > 0.0
    ph, vh = prev.p_hat, prev.v_hat
    v_pred = tuple(vh[i] + dt * accel[i] for i in range(3))
    p_pred = tuple(ph[i] + dt * 0.5 * (vh[i] + v_pred[i]) for i in range(3))
    age = prev.age_s + dt
    new = _is_new((*p, *v), (*prev.p_sample, *prev.v_sample), ops)
    kv = ops.where(new, 1.0 - ops.exp(-l_velocity * age), 0.0)
    kp = ops.where(new, 1.0 - ops.exp(-l_position * age), 0.0)
    v_hat = tuple(ops.where(on, v_pred[i] + kv * (v[i] - v_pred[i]), v[i]) for i in range(3))
    p_hat = tuple(ops.where(on, p_pred[i] + kp * (p[i] - p_pred[i]), p[i]) for i in range(3))
    return TranslationPrediction(
        p_hat,  # type: ignore[arg-type]
        v_hat,  # type: ignore[arg-type]
        p,
        v,
        ops.where(new, 0.0, age),
    )


def predict_attitude(q: Quat, w_b: Vec, age_s: Scalar, ops: Ops) -> Quat:
    """``q exp(w_b age / 2)``: the attitude ``age_s`` [s] after the sample ``q`` (w, x, y, z)
    at the body rates ``w_b`` [rad/s] (constant over the hold)."""
    n = ops.sqrt(w_b[0] * w_b[0] + w_b[1] * w_b[1] + w_b[2] * w_b[2])
    half = 0.5 * n * age_s
    # sin(half) / n, with its limit age / 2 at n -> 0
    k = ops.where(half > 1e-8, ops.sin(half) / ops.where(n > 0.0, n, 1.0), 0.5 * age_s)
    return quat_multiply(q, (ops.cos(half), k * w_b[0], k * w_b[1], k * w_b[2]))
