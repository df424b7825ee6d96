"""The motor form of sec. 4 computed with the algebra: M_r, M_e, log M_e and the moment point.

World ENU, body FLU, SI units; 6-bivectors ``(e23, e31, e12 | e41, e42, e43)`` as components
(one vehicle's floats or a batch's (N,) arrays, :mod:`.ops`).

- :func:`error_motor`: ``M_r = T(t_r) R_d`` (eq. 48, factor order of ``M = T R``),
  ``M = T(t) R_s``, ``M_e = M_r ~M`` and ``z1 = log M_e`` (six components, the half-angle
  convention of eq. 33: a pure translation error ``d`` has dual part ``d / 2``). With the
  moment point at the world origin this is the printed error; at the centre of mass it is
  ``log(~T M_e T) = log(T(t_r - t) R_d ~R_s)``. The rotation parts are equal in both; the
  dual parts are equal when the vehicle is at the origin or when ``R_d = R_s``. The law's
  translational error is the translation ``d`` of ``M_e = T(d) R_e``.
- :func:`twisting_term`: the super-twisting term of eq. (56) on the sliding twist
  ``z2 = V_d - V``. Given about the centre of mass, ``z2_C``; the printed ``V_S`` takes
  moments about the world origin, ``z2_O = T z2_C ~T`` (``u = v - omega x t``). The law
  written about the origin, ``U_O = V_d' - F + STA(z2_O)``, is in centre-of-mass
  coordinates ``~T STA(z2_O) T + [I_m v, z2_C]`` plus the same feed-forward, where the
  commutator (``(ab - ba) / 2``) is the rate of the transport (``T' ~T = I_m v / 2``); it
  closes ``z2_O' = -STA(z2_O) - w_O`` exactly. With the moment point at the centre of mass
  it is ``STA(z2_C)``. The two agree when the vehicle is at the origin at rest (``t = 0``,
  ``v = 0``); elsewhere the origin form feeds ``t x`` the rotational sliding error into the
  translational part, scaled by the translational gains (docs/derivation.md, "Moment
  point").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Literal

from mcopter_offboard.algebra import Motor
from mcopter_offboard.model import cross

from .ops import Ops, Scalar

__all__ = [
    "MomentPoint",
    "error_motor",
    "from_origin",
    "transport",
    "twisting_term",
]

MomentPoint = Literal["centre_of_mass", "world_origin"]
Six = tuple[Scalar, Scalar, Scalar, Scalar, Scalar, Scalar]
#: The super-twisting of one 6-bivector (rotation part first), components in, out.
Twisting = Callable[[Sequence[Scalar]], Sequence[Scalar]]


def _translator(t: Sequence[Scalar], ops: Ops, sign: float = 1.0) -> Motor:
    h = 0.5 * sign
    return ops.motor((1.0, 0.0, 0.0, 0.0, h * t[0], h * t[1], h * t[2], 0.0))


def _rotor(q: Sequence[Scalar], ops: Ops) -> Motor:
    return ops.motor((q[0], -q[1], -q[2], -q[3], 0.0, 0.0, 0.0, 0.0))


def error_motor(
    q_d: Sequence[Scalar],
    t_r: Sequence[Scalar],
    q: Sequence[Scalar],
    t: Sequence[Scalar],
    moment_point: MomentPoint,
    ops: Ops,
) -> Motor:
    """``M_e = M_r ~M`` of the reference ``(q_d, t_r)`` and the vehicle ``(q, t)`` (Hamilton
    (w, x, y, z), positions [m]) about ``moment_point``. ``log()`` is ``z1`` (six
    components); ``translation()`` is ``d`` of ``M_e = T(d) R_e``: ``t_r - t`` about the
    centre of mass, ``t_r - R_e t`` about the world origin, the paper's dual part
    ``t_r - t_S`` of its ``z1 = log(R_d ~R_s) + (t_r - t_S) I_m`` (the exact logarithm's dual
    part equals ``d / 2`` only to first order in the rotation error: a screw mixes it in)."""
    r_e = _rotor(q_d, ops) * _rotor(q, ops).reverse()  # R_d ~R_s
    if moment_point == "centre_of_mass":  # ~T (T_r R_d ~R_s ~T) T = T(t_r - t) R_d ~R_s
        return _translator((t_r[0] - t[0], t_r[1] - t[1], t_r[2] - t[2]), ops) * r_e
    # M_r ~M = T(t_r) R_d ~R_s ~T(t), M_r = T(t_r) R_d (eq. 48), M = T(t) R_s
    return _translator(t_r, ops) * r_e * _translator(t, ops, -1.0)


def transport(b: Sequence[Scalar], t: Sequence[Scalar], sign: float = 1.0) -> Six:
    """``T(t) b ~T(t)`` (``sign = -1``: ``~T b T``): a twist or wrench ``b = (r | d)`` about
    the point ``t`` re-expressed about the world origin (and back), in the closed form of the
    motor product, ``(r | d + sign r x t)`` (``tests/test_motor_form.py`` checks it against
    ``Motor.apply_lines``)."""
    m = cross((b[0], b[1], b[2]), t)
    return (b[0], b[1], b[2], b[3] + sign * m[0], b[4] + sign * m[1], b[5] + sign * m[2])


def from_origin(
    u_o: Sequence[Scalar], z2_c: Sequence[Scalar], t: Sequence[Scalar], v: Sequence[Scalar]
) -> Six:
    """The STA term ``u_o`` computed on ``z2_O = transport(z2_c, t)`` in centre-of-mass
    coordinates: ``~T u_o T + [I_m v, z2_c]`` (module docstring); the commutator of the pure
    translation ``(0 | v)`` with ``(r | d)`` is ``(0 | -(v x r))`` (checked against
    ``algebra.commutator``)."""
    back = transport(u_o, t, -1.0)
    m = cross(v, (z2_c[0], z2_c[1], z2_c[2]))
    return (back[0], back[1], back[2], back[3] - m[0], back[4] - m[1], back[5] - m[2])


def twisting_term(
    z2_c: Sequence[Scalar],
    t: Sequence[Scalar],
    v: Sequence[Scalar],
    sta: Twisting,
    moment_point: MomentPoint,
) -> Six:
    """The STA term of eq. (56) in centre-of-mass coordinates (module docstring), for the
    sliding twist ``z2_c`` about the centre of mass at ``t`` [m] moving with ``v`` [m/s]."""
    if moment_point == "centre_of_mass":
        u = sta(z2_c)
        return (u[0], u[1], u[2], u[3], u[4], u[5])
    return from_origin(sta(transport(z2_c, t)), z2_c, t, v)
