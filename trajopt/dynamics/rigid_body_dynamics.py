"""Inverse dynamics (RNEA) and the joint-space mass matrix (CRBA), as pinocchio computes them.

The equation of motion in pinocchio's coordinates is

.. math::

    M(q) \\dot v + h(q, v) = \\tau, \\qquad h(q, v) = C(q, v) v + g(q),

where ``M`` includes the rotor inertias ``diag(armature)`` and the RNEA adds
``armature * a`` (both as pinocchio 3+ does). RNEA, in each joint frame ``i``:

.. math::

    v_i = {}^iX_{\\lambda(i)} v_{\\lambda(i)} + S_i \\dot q_i, \\quad
    a_i = {}^iX_{\\lambda(i)} a_{\\lambda(i)} + S_i \\ddot q_i + v_i \\times S_i \\dot q_i,
    \\quad a_0 = -g,

    f_i = Y_i a_i + v_i \\times^* Y_i v_i, \\quad \\tau_i = S_i^T f_i, \\quad
    f_{\\lambda(i)} \\mathrel{+}= {}^{\\lambda(i)}X_i^* f_i.

CRBA: composite inertias ``Y^c_{\\lambda(i)} += {}^{\\lambda(i)}X_i^* Y^c_i``, then
``M_{ii} = S_i^T Y^c_i S_i`` and ``M_{ji} = S_j^T {}^jX_i^* Y^c_i S_i`` up the support.
"""

from __future__ import annotations

import casadi as cs

from trajopt.dynamics.kinematic_tree import KinematicTree
from trajopt.dynamics.kinematics import (
    forward_pass,
    joint_placements,
    motion_subspace,
    project_force,
)
from trajopt.dynamics.spatial import (
    Expr,
    Force,
    Inertia,
    add,
    force_act,
    inertia_act,
    inertia_add,
    inertia_times_motion,
    motion_cross_force,
)


def body_inertias(tree: KinematicTree) -> list[Inertia]:
    """Constant spatial inertia of each body in its joint frame (index 0: the universe)."""
    inertias: list[Inertia] = [(0.0, cs.DM.zeros(3), cs.DM.zeros(3, 3))]
    for joint in tree.joints:
        inertias.append((joint.mass, cs.DM(joint.first_moment), cs.DM(joint.inertia_about_origin)))
    return inertias


def rnea(tree: KinematicTree, q: Expr, v: Expr, a: Expr, gravity: bool = True) -> Expr:
    """Generalised forces ``tau = M(q) a + h(q, v)`` (nv,) [N m, N] (gravity optional)."""
    local, _ = joint_placements(tree, q)
    a0 = cs.DM(-tree.gravity) if gravity else cs.DM.zeros(3)
    velocity, acceleration = forward_pass(tree, local, v, a, a0)
    inertias = body_inertias(tree)
    forces: list[Force] = [(cs.DM.zeros(3), cs.DM.zeros(3))]
    for i in range(1, len(tree.joints) + 1):
        Y = inertias[i]
        momentum = inertia_times_motion(Y, velocity[i])
        forces.append(
            add(inertia_times_motion(Y, acceleration[i]), motion_cross_force(velocity[i], momentum))
        )
    tau: list[Expr] = [None] * len(tree.joints)
    for i in range(len(tree.joints), 0, -1):
        joint = tree.joint(i)
        tau[i - 1] = project_force(joint, forces[i])
        if joint.parent != 0:
            forces[joint.parent] = add(forces[joint.parent], force_act(local[i], forces[i]))
    return cs.vertcat(*tau) + cs.DM(tree.armature) * a


def crba(tree: KinematicTree, q: Expr) -> Expr:
    """Joint-space mass matrix ``M(q)`` (nv, nv), symmetric, armature on the diagonal."""
    local, _ = joint_placements(tree, q)
    composite = body_inertias(tree)
    for i in range(len(tree.joints), 0, -1):
        parent = tree.joint(i).parent
        if parent != 0:
            composite[parent] = inertia_add(composite[parent], inertia_act(local[i], composite[i]))
    M = type(q).zeros(tree.nv, tree.nv)
    for i in range(1, len(tree.joints) + 1):
        joint_i = tree.joint(i)
        cols = slice(joint_i.idx_v, joint_i.idx_v + joint_i.nv)
        F = [inertia_times_motion(composite[i], s) for s in motion_subspace(joint_i)]
        j = i
        while j > 0:
            joint_j = tree.joint(j)
            rows = slice(joint_j.idx_v, joint_j.idx_v + joint_j.nv)
            block = cs.horzcat(*[project_force(joint_j, f) for f in F])
            if j == i:  # exact symmetry: R I R^T is symmetric only up to rounding
                M[rows, cols] = 0.5 * (block + block.T) if joint_i.nv > 1 else block
            else:
                M[rows, cols] = block
                M[cols, rows] = block.T
            if joint_j.parent != 0:
                F = [force_act(local[j], f) for f in F]
            j = joint_j.parent
    return M + cs.diag(cs.DM(tree.armature))
