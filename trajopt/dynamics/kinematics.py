"""Forward kinematics, frame Jacobians, frame acceleration drift and centre of mass.

All quantities follow pinocchio. Joint ``i`` sits in its parent at
``placement_in_parent[i] = jointPlacement[i] * X_J(q_i)`` and in the world at
``placement_in_world[i] = placement_in_world[parent] * placement_in_parent[i]``.

The frame Jacobian is LOCAL_WORLD_ALIGNED (origin at the frame, axes of the world): column
``k`` of a joint ``j`` with motion subspace column ``s = (s_v, s_w)`` is

.. math::

    J_k = \\begin{bmatrix} R_j s_v + (R_j s_w) \\times (p_f - p_j) \\\\ R_j s_w \\end{bmatrix}.

The drift ``\\dot J v`` is the classical acceleration of the frame at zero joint
acceleration, ``(R_f (a_v + \\omega \\times v_v), R_f a_w)`` with the frame's LOCAL spatial
velocity ``(v_v, \\omega)`` and acceleration ``(a_v, a_w)`` without gravity.
"""

from __future__ import annotations

import casadi as cs

from trajopt.dynamics.kinematic_tree import JointDescription, KinematicTree
from trajopt.dynamics.spatial import (
    Expr,
    Force,
    Motion,
    Placement,
    add,
    compose,
    motion_act_inverse,
    motion_cross,
    rotation_about_axis,
    rotation_from_quaternion,
    scale,
)


def motion_subspace(joint: JointDescription) -> list[Motion]:
    """Columns ``S`` (one motion per joint velocity) in the joint frame."""
    zero = cs.DM.zeros(3)
    axis = cs.DM(joint.axis)
    if joint.kind == "revolute":
        return [(zero, axis)]
    if joint.kind == "prismatic":
        return [(axis, zero)]
    eye = cs.DM.eye(3)
    return [(eye[:, k], zero) for k in range(3)] + [(zero, eye[:, k]) for k in range(3)]


def joint_motion(joint: JointDescription, x: Expr) -> Motion:
    """``S x`` for the joint's slice ``x`` of a velocity or acceleration."""
    if joint.kind == "free_flyer":
        return x[0:3], x[3:6]
    return scale(motion_subspace(joint)[0], x[0])


def project_force(joint: JointDescription, force: Force) -> Expr:
    """``S^T f``: the generalised force (nv_joint,) of a spatial force on the joint."""
    if joint.kind == "free_flyer":
        return cs.vertcat(force[0], force[1])
    if joint.kind == "revolute":
        return cs.dot(cs.DM(joint.axis), force[1])
    return cs.dot(cs.DM(joint.axis), force[0])


def _joint_slice(x: Expr, joint: JointDescription, size: int, start: int) -> Expr:
    return x[start : start + size]


def placement_in_parent(joint: JointDescription, q: Expr) -> Placement:
    """Placement of the joint frame in its parent joint frame at configuration ``q``."""
    R0 = cs.DM(joint.rotation_joint_to_parent)
    p0 = cs.DM(joint.position_joint_in_parent)
    qi = _joint_slice(q, joint, joint.nq, joint.idx_q)
    if joint.kind == "revolute":
        return R0 @ rotation_about_axis(joint.axis, qi[0]), p0
    if joint.kind == "prismatic":
        return R0, p0 + R0 @ (cs.DM(joint.axis) * qi[0])
    return R0 @ rotation_from_quaternion(qi[3:7]), p0 + R0 @ qi[0:3]


def joint_placements(tree: KinematicTree, q: Expr) -> tuple[list[Placement], list[Placement]]:
    """Placements of every joint in its parent and in the world (index 0: the universe)."""
    identity: Placement = (cs.DM.eye(3), cs.DM.zeros(3))
    local = [identity]
    world = [identity]
    for i, joint in enumerate(tree.joints, start=1):
        local.append(placement_in_parent(joint, q))
        world.append(compose(world[joint.parent], local[i]))
    return local, world


def forward_pass(
    tree: KinematicTree,
    local: list[Placement],
    v: Expr,
    a: Expr,
    acceleration_of_universe: Expr,
) -> tuple[list[Motion], list[Motion]]:
    """LOCAL spatial velocities and accelerations of every joint (index 0: the universe).

    Args:
        tree: the kinematic tree.
        local: placements in parent from :func:`joint_placements`.
        v: generalised velocity (nv,).
        a: generalised acceleration (nv,).
        acceleration_of_universe: (3,) [m/s^2] linear acceleration given to the universe
            (``-gravity`` in the RNEA, zero for pure kinematics).
    """
    zero = cs.DM.zeros(3)
    velocity: list[Motion] = [(zero, zero)]
    acceleration: list[Motion] = [(acceleration_of_universe, zero)]
    for i, joint in enumerate(tree.joints, start=1):
        v_joint = joint_motion(joint, _joint_slice(v, joint, joint.nv, joint.idx_v))
        a_joint = joint_motion(joint, _joint_slice(a, joint, joint.nv, joint.idx_v))
        vi = add(motion_act_inverse(local[i], velocity[joint.parent]), v_joint)
        ai = add(motion_act_inverse(local[i], acceleration[joint.parent]), a_joint)
        if joint.parent != 0:  # at the root v_i = v_joint, so v_i x v_joint = 0
            ai = add(ai, motion_cross(vi, v_joint))
        velocity.append(vi)
        acceleration.append(ai)
    return velocity, acceleration


def frame_placement(tree: KinematicTree, world: list[Placement], name: str) -> Placement:
    """Rotation (frame to world) and position [m] in world of frame ``name``."""
    frame = tree.frame(name)
    return compose(
        world[frame.joint],
        (cs.DM(frame.rotation_frame_to_joint), cs.DM(frame.position_frame_in_joint)),
    )


def frame_jacobian(tree: KinematicTree, world: list[Placement], name: str, like: Expr) -> Expr:
    """LOCAL_WORLD_ALIGNED Jacobian (6, nv) of frame ``name``: rows ``[linear; angular]``.

    Args:
        tree: the kinematic tree.
        world: placements in world from :func:`joint_placements`.
        name: frame name.
        like: an expression of the symbol type (SX or MX) the Jacobian is built in.
    """
    frame = tree.frame(name)
    position_frame_in_world = frame_placement(tree, world, name)[1]
    J = type(like).zeros(6, tree.nv)
    for j in tree.support(frame.joint):
        joint = tree.joint(j)
        R, p = world[j]
        lever = position_frame_in_world - p
        for k, (s_v, s_w) in enumerate(motion_subspace(joint)):
            w = R @ s_w
            J[0:3, joint.idx_v + k] = R @ s_v + cs.cross(w, lever)
            J[3:6, joint.idx_v + k] = w
    return J


def frame_classical_acceleration(
    tree: KinematicTree,
    world: list[Placement],
    velocity: list[Motion],
    acceleration: list[Motion],
    name: str,
) -> Expr:
    """Classical acceleration (6,) of frame ``name``, LOCAL_WORLD_ALIGNED, [m/s^2; rad/s^2].

    With ``velocity``/``acceleration`` from :func:`forward_pass` at ``a = 0`` and no gravity
    this is the drift ``Jdot v`` of the contact constraint ``J a + Jdot v = 0``.
    """
    frame = tree.frame(name)
    placement_frame_in_joint = (
        cs.DM(frame.rotation_frame_to_joint),
        cs.DM(frame.position_frame_in_joint),
    )
    v_v, v_w = motion_act_inverse(placement_frame_in_joint, velocity[frame.joint])
    a_v, a_w = motion_act_inverse(placement_frame_in_joint, acceleration[frame.joint])
    R = frame_placement(tree, world, name)[0]
    return cs.vertcat(R @ (a_v + cs.cross(v_w, v_v)), R @ a_w)


def center_of_mass(tree: KinematicTree, world: list[Placement]) -> Expr:
    """Position [m] of the robot's centre of mass in the world (3,)."""
    total = 0
    for i, joint in enumerate(tree.joints, start=1):
        R, p = world[i]
        total = total + R @ cs.DM(joint.first_moment) + joint.mass * p
    return total / tree.total_mass
