"""Integration and difference on the configuration manifold, as pinocchio's ``integrate``.

The free-flyer is SE(3): its velocity ``v = (v_b, omega_b)`` is expressed in the base frame
(LOCAL), and

.. math::

    \\mathrm{integrate}(q, v) = q \\oplus v = M(q) \\exp_6(v), \\qquad
    \\mathrm{difference}(q_0, q_1) = \\log_6\\left(M(q_0)^{-1} M(q_1)\\right),

with :math:`\\exp_6(v) = (\\exp_3(\\omega), V(\\omega) v_b)` and
:math:`V(\\omega) = I + \\frac{1 - \\cos\\theta}{\\theta^2}[\\omega]_\\times
+ \\frac{\\theta - \\sin\\theta}{\\theta^3}[\\omega]_\\times^2`, :math:`\\theta = |\\omega|`.
The rotation is composed on quaternions (``quat_0 * exp(omega)``), then first-order
normalised as pinocchio does. Revolute and prismatic joints are Euclidean: ``q + v``.
"""

from __future__ import annotations

import casadi as cs

from trajopt.dynamics.kinematic_tree import KinematicTree
from trajopt.dynamics.spatial import (
    Expr,
    quaternion_multiply,
    rotation_from_quaternion,
    safe_angle_function,
    skew,
)

# Each angle function as (exact in theta [rad], Taylor series in theta^2 [rad^2]).
HALF_SINC = (lambda t: cs.sin(t / 2) / t, lambda s: 0.5 - s / 48)
HALF_COS = (lambda t: cs.cos(t / 2), lambda s: 1 - s / 8)
V_FIRST = (lambda t: 2 * cs.sin(t / 2) ** 2 / t**2, lambda s: 0.5 - s / 24)
V_SECOND = (lambda t: (t - cs.sin(t)) / t**3, lambda s: 1 / 6 - s / 120)
V_INVERSE_SECOND = (
    lambda t: (1 - (t / 2) * cs.cos(t / 2) / cs.sin(t / 2)) / t**2,
    lambda s: 1 / 12 + s / 720,
)


def atan_ratio_series(s2: Expr, w: Expr) -> Expr:
    """Taylor series of ``2 atan2(s, w) / s`` in ``s2 = s^2`` for ``w > 0``."""
    return 2 / w - 2 * s2 / (3 * w**3)


def _quaternion_exp(omega: Expr) -> Expr:
    """Unit quaternion ``[x, y, z, w]`` of the rotation vector ``omega`` [rad]."""
    t2 = cs.dot(omega, omega)
    half_sinc = safe_angle_function(t2, *HALF_SINC)
    half_cos = safe_angle_function(t2, *HALF_COS)
    return cs.vertcat(half_sinc * omega, half_cos)


def _left_jacobian_times(omega: Expr, x: Expr) -> Expr:
    """``V(omega) x``: the translation of ``exp6((x, omega))``."""
    t2 = cs.dot(omega, omega)
    a = safe_angle_function(t2, *V_FIRST)
    b = safe_angle_function(t2, *V_SECOND)
    W = skew(omega)
    return x + a * (W @ x) + b * (W @ (W @ x))


def _quaternion_log(quat: Expr) -> Expr:
    """Rotation vector [rad] of a unit quaternion, angle in [0, pi] (as pinocchio's log3)."""
    sign = cs.if_else(quat[3] < 0, -1.0, 1.0)
    u = sign * quat[:3]
    w = sign * quat[3]
    s2 = cs.dot(u, u)
    factor = safe_angle_function(
        s2, lambda s: 2 * cs.atan2(s, w) / s, lambda s2_: atan_ratio_series(s2_, w)
    )
    return factor * u


def _inverse_left_jacobian_times(omega: Expr, x: Expr) -> Expr:
    """``V(omega)^-1 x``: the linear part of ``log6`` for a translation ``x``."""
    t2 = cs.dot(omega, omega)
    beta = safe_angle_function(t2, *V_INVERSE_SECOND)
    W = skew(omega)
    return x - 0.5 * (W @ x) + beta * (W @ (W @ x))


def integrate(tree: KinematicTree, q: Expr, v: Expr) -> Expr:
    """Configuration (nq,) reached from ``q`` (nq,) by moving along ``v`` (nv,) for unit time."""
    parts = []
    for joint in tree.joints:
        iq, iv = joint.idx_q, joint.idx_v
        if joint.kind == "free_flyer":
            p, quat = q[iq : iq + 3], q[iq + 3 : iq + 7]
            lin, ang = v[iv : iv + 3], v[iv + 3 : iv + 6]
            p_next = p + rotation_from_quaternion(quat) @ _left_jacobian_times(ang, lin)
            quat_next = quaternion_multiply(quat, _quaternion_exp(ang))
            quat_next = quat_next * ((3 - cs.dot(quat_next, quat_next)) / 2)
            parts += [p_next, quat_next]
        else:
            parts.append(q[iq : iq + joint.nq] + v[iv : iv + joint.nv])
    return cs.vertcat(*parts)


def difference(tree: KinematicTree, q0: Expr, q1: Expr) -> Expr:
    """Velocity (nv,) that integrates ``q0`` into ``q1`` in unit time (pinocchio's order)."""
    parts = []
    for joint in tree.joints:
        iq = joint.idx_q
        if joint.kind == "free_flyer":
            p0, quat0 = q0[iq : iq + 3], q0[iq + 3 : iq + 7]
            p1, quat1 = q1[iq : iq + 3], q1[iq + 3 : iq + 7]
            conj0 = cs.vertcat(-quat0[:3], quat0[3])
            omega = _quaternion_log(quaternion_multiply(conj0, quat1))
            p_rel = rotation_from_quaternion(quat0).T @ (p1 - p0)
            parts += [_inverse_left_jacobian_times(omega, p_rel), omega]
        else:
            parts.append(q1[iq : iq + joint.nq] - q0[iq : iq + joint.nq])
    return cs.vertcat(*parts)
