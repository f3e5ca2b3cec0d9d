"""Spatial algebra on CasADi expressions (SX or MX), in pinocchio's conventions.

Motions are pairs ``(linear, angular)`` and forces pairs ``(force, torque)`` of 3-vectors,
both expressed in some frame; a placement ``(R, p)`` of frame B in frame A is the rotation
``R`` (B to A) and the position ``p`` [m] of B's origin in A. Working on 3-vectors instead of
6x6 matrices keeps the symbolic graphs small.

Functions of the rotation angle that are 0/0 at zero use a Taylor branch below
``SMALL_ANGLE_SQUARED``, so values *and derivatives* stay finite at zero velocity.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeAlias

import casadi as cs
import numpy as np

# A CasADi SX, MX or DM expression. ``Any``: casadi's stubs do not type operations that
# mix the three (SX @ DM, MX - DM), which every algorithm here does.
Expr: TypeAlias = Any
Motion = tuple[Expr, Expr]
Force = tuple[Expr, Expr]
Placement = tuple[Expr, Expr]

SMALL_ANGLE_SQUARED = 1e-8  # [rad^2] below it, angle functions use a two-term Taylor series
# (the next term is O(theta^4) < 1e-16 relative: exact to double precision)


def skew(x: Expr) -> Expr:
    """Cross-product matrix ``[x]_x`` (3, 3) of a 3-vector."""
    return cs.vertcat(
        cs.horzcat(0, -x[2], x[1]),
        cs.horzcat(x[2], 0, -x[0]),
        cs.horzcat(-x[1], x[0], 0),
    )


def rotation_from_quaternion(quat_xyzw: Expr) -> Expr:
    """Rotation matrix (3, 3) of a quaternion ``[x, y, z, w]`` (Eigen's formula, as pinocchio)."""
    x, y, z, w = quat_xyzw[0], quat_xyzw[1], quat_xyzw[2], quat_xyzw[3]
    tx, ty, tz = 2 * x, 2 * y, 2 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    return cs.vertcat(
        cs.horzcat(1 - (tyy + tzz), txy - twz, txz + twy),
        cs.horzcat(txy + twz, 1 - (txx + tzz), tyz - twx),
        cs.horzcat(txz - twy, tyz + twx, 1 - (txx + tyy)),
    )


def quaternion_multiply(a: Expr, b: Expr) -> Expr:
    """Hamilton product ``a * b`` of quaternions stored ``[x, y, z, w]``."""
    av, aw = a[:3], a[3]
    bv, bw = b[:3], b[3]
    return cs.vertcat(aw * bv + bw * av + cs.cross(av, bv), aw * bw - cs.dot(av, bv))


def rotation_about_axis(axis: np.ndarray, angle: Expr) -> Expr:
    """Rotation (3, 3) by ``angle`` [rad] about a constant unit ``axis`` (Rodrigues)."""
    K = cs.DM(_skew_np(axis))
    return cs.DM.eye(3) + cs.sin(angle) * K + (1 - cs.cos(angle)) * (K @ K)


def _skew_np(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def safe_angle_function(
    theta2: Expr, exact: Callable[[Expr], Expr], taylor: Callable[[Expr], Expr]
) -> Expr:
    """``exact(theta)`` away from zero, ``taylor(theta2)`` near it, with finite derivatives.

    Args:
        theta2: squared angle [rad^2].
        exact: function of the angle ``theta = sqrt(theta2)`` [rad].
        taylor: its series in ``theta2``, used when ``theta2 < SMALL_ANGLE_SQUARED``.
    """
    small = theta2 < SMALL_ANGLE_SQUARED
    theta = cs.sqrt(cs.if_else(small, 1.0, theta2))  # never sqrt(0): no inf derivative
    return cs.if_else(small, taylor(theta2), exact(theta))


# ------------------------------------------------------------------------ motions and forces
def motion_act_inverse(placement: Placement, motion: Motion) -> Motion:
    """Motion expressed in A moved to B, for ``placement`` = B in A: ``X_B^A`` inverse."""
    R, p = placement
    v, w = motion
    return R.T @ (v - cs.cross(p, w)), R.T @ w


def motion_act(placement: Placement, motion: Motion) -> Motion:
    """Motion expressed in B moved to A, for ``placement`` = B in A."""
    R, p = placement
    w = R @ motion[1]
    return R @ motion[0] + cs.cross(p, w), w


def force_act(placement: Placement, force: Force) -> Force:
    """Force expressed in B moved to A, for ``placement`` = B in A."""
    R, p = placement
    f = R @ force[0]
    return f, R @ force[1] + cs.cross(p, f)


def motion_cross(a: Motion, b: Motion) -> Motion:
    """Spatial motion cross product ``a x b``."""
    return cs.cross(a[1], b[0]) + cs.cross(a[0], b[1]), cs.cross(a[1], b[1])


def motion_cross_force(v: Motion, f: Force) -> Force:
    """Spatial cross product of a motion with a force, ``v x* f``."""
    return cs.cross(v[1], f[0]), cs.cross(v[1], f[1]) + cs.cross(v[0], f[0])


def add(a: tuple[Expr, Expr], b: tuple[Expr, Expr]) -> tuple[Expr, Expr]:
    """Sum of two motions or two forces."""
    return a[0] + b[0], a[1] + b[1]


def scale(a: tuple[Expr, Expr], s: Expr) -> tuple[Expr, Expr]:
    """Motion or force times a scalar."""
    return a[0] * s, a[1] * s


def compose(a: Placement, b: Placement) -> Placement:
    """Placement ``a * b`` (C in A from B in A and C in B)."""
    return a[0] @ b[0], a[1] + a[0] @ b[1]


# --------------------------------------------------------------------------------- inertias
Inertia = tuple[Expr, Expr, Expr]  # (mass [kg], first moment m c [kg m], I about origin)


def inertia_times_motion(inertia: Inertia, motion: Motion) -> Force:
    """Momentum ``Y v`` of a body of spatial inertia ``Y`` moving with twist ``v``."""
    m, h, Io = inertia
    v, w = motion
    return m * v - cs.cross(h, w), Io @ w + cs.cross(h, v)


def inertia_act(placement: Placement, inertia: Inertia) -> Inertia:
    """Spatial inertia expressed in B moved to A, for ``placement`` = B in A.

    .. math::

        h_A = R h + m p, \\qquad
        I_{o,A} = R I_o R^T - [R h]_\\times [p]_\\times - [p]_\\times [R h]_\\times
        - m [p]_\\times^2
    """
    R, p = placement
    m, h, Io = inertia
    Rh = R @ h
    P = skew(p)
    RH = skew(Rh)
    return m, Rh + m * p, R @ Io @ R.T - RH @ P - P @ RH - m * (P @ P)


def inertia_add(a: Inertia, b: Inertia) -> Inertia:
    """Sum of two spatial inertias expressed in the same frame."""
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]
