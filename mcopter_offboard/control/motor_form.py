"""The motor form of sec. 4 computed with the algebra: M_r, M_e, log M_e and the moment point.

World ENU, body FLU, SI units; 6-bivectors ``(e23, e31, e12 | e41, e42, e43)`` as components
(one vehicle's floats or a batch's (N,) arrays, :mod:`.ops`).

- :func:`tracking_error_log`: ``M_r = T(t_r) R_d`` (eq. 48, factor order of ``M = T R``),
  ``M = T(t) R_s``, ``M_e = M_r ~M`` and ``z1 = log M_e`` (six components, the half-angle
  convention of eq. 33: a pure translation error ``d`` has dual part ``d / 2``). With the
  moment point at the world origin this is the printed error; at the centre of mass it is
  ``log(~T M_e T) = log(T(t_r - t) R_d ~R_s)``. The rotation parts are equal in both; the
  dual parts are equal when the vehicle is at the origin or when ``R_d = R_s``.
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

from mcopter_offboard.algebra import Motor, commutator

from .ops import Ops, Scalar

__all__ = ["MomentPoint", "tracking_error_log", "transport", "twisting_term"]

MomentPoint = Literal["centre_of_mass", "world_origin"]
Six = tuple[Scalar, Scalar, Scalar, Scalar, Scalar, Scalar]
#: The super-twisting of one 6-bivector (rotation part first), components in, out.
Twisting = Callable[[Sequence[Scalar]], Sequence[Scalar]]


def _translator(t: Sequence[Scalar], ops: Ops, sign: float = 1.0) -> Motor:
    h = 0.5 * sign
    return ops.motor((1.0, 0.0, 0.0, 0.0, h * t[0], h * t[1], h * t[2], 0.0))


def _rotor(q: Sequence[Scalar], ops: Ops) -> Motor:
    return ops.motor((q[0], -q[1], -q[2], -q[3], 0.0, 0.0, 0.0, 0.0))


def _six(b: object, ops: Ops) -> Six:
    c = ops.bivector(b)
    return (c[0], c[1], c[2], c[3], c[4], c[5])


def tracking_error_log(
    q_d: Sequence[Scalar],
    t_r: Sequence[Scalar],
    q: Sequence[Scalar],
    t: Sequence[Scalar],
    moment_point: MomentPoint,
    ops: Ops,
) -> Six:
    """``z1 = log M_e`` (six components) of the reference ``(q_d, t_r)`` and the vehicle
    ``(q, t)`` (Hamilton (w, x, y, z), positions [m])."""
    m_r = _translator(t_r, ops) * _rotor(q_d, ops)  # eq. (48)
    m = _translator(t, ops) * _rotor(q, ops)
    m_e = m_r * m.reverse()
    if moment_point == "centre_of_mass":
        m_e = _translator(t, ops, -1.0) * m_e * _translator(t, ops)
    return _six(m_e.log(), ops)


def transport(b: Sequence[Scalar], t: Sequence[Scalar], ops: Ops, sign: float = 1.0) -> Six:
    """``T(t) b ~T(t)`` (``sign = -1``: ``~T b T``): a twist or wrench about the point ``t``
    re-expressed about the world origin (and back)."""
    return _six(_translator(t, ops, sign).apply_lines(ops.bivector_array(b)), ops)


def twisting_term(
    z2_c: Sequence[Scalar],
    t: Sequence[Scalar],
    v: Sequence[Scalar],
    sta: Twisting,
    moment_point: MomentPoint,
    ops: Ops,
) -> Six:
    """The STA term of eq. (56) in centre-of-mass coordinates (module docstring), for the
    sliding twist ``z2_c`` about the centre of mass at ``t`` [m] moving with ``v`` [m/s]."""
    if moment_point == "centre_of_mass":
        u = sta(z2_c)
        return (u[0], u[1], u[2], u[3], u[4], u[5])
    u_o = sta(transport(z2_c, t, ops))
    back = transport(u_o, t, ops, -1.0)
    rate = _six(
        commutator(
            ops.bivector_array((0.0 * v[0], 0.0 * v[0], 0.0 * v[0], v[0], v[1], v[2])),
            ops.bivector_array(z2_c),
        ),
        ops,
    )
    return tuple(back[i] + rate[i] for i in range(6))  # type: ignore[return-value]
