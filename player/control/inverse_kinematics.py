r"""``InverseKinematics``: joint references q^d, v^d, a^d from base and foot references.

The base part of q^d is the reference pose itself; the arm is held at ``ARM_FOLDED`` and
the passive wheel where it is. Each leg's three joints come from the closed form of
:class:`~player.control.leg_kinematics.LegKinematics` for the foot target in the base frame,
:math:`p_i^b = R^\top (p_i^{ref} - p_{base})`, within the joint limits.

Velocities and accelerations, with :math:`v_b, \omega` the base's velocity in the base frame
(pinocchio's free-flyer convention), :math:`p_i` the foot in the base frame, :math:`J_i`
(3, 3) its leg Jacobian and :math:`\dot J_i \dot q_i` its acceleration at zero joint
acceleration: from :math:`R^\top \dot p_i^{world} = v_b + \omega \times p_i + J_i \dot q_i`
and its derivative,

.. math::

    J_i \dot q_i = R^\top \dot p_i^{ref} - v_b - \omega \times p_i, \qquad
    J_i \ddot q_i = R^\top \ddot p_i^{ref} - \dot v_b
    - \omega \times (v_b + \omega \times p_i + 2 J_i \dot q_i) - \dot J_i \dot q_i,

each solved by damped least squares,
:math:`\dot q_i = J_i^\top (J_i J_i^\top + \lambda^2 I)^{-1} r`, with the base's
:math:`\dot v_b = R^\top a^{ref} - \omega \times v_b` and zero angular acceleration.

All per-leg arithmetic is on Python floats (see :mod:`player.control.leg_kinematics`);
the only numpy work per tick is writing the results into the preallocated ``q_d``, ``v_d``,
``a_d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import robot_description as rd
from models.robot_model import ARM_FOLDED, RobotModel
from player.control.leg_kinematics import LegKinematics
from player.control.reference import WholeBodyReference
from player.indexing import as_slice

_LEG_JOINTS = ("hip", "thigh", "calf")


@dataclass(frozen=True, slots=True)
class InverseKinematicsConfig:
    """Settings of the leg inverse kinematics."""

    damping_rates: float = 1e-4  # [m] lambda of the velocity and acceleration solves
    acceleration_feed_forward: bool = True  # compute a^d (else a^d = 0)


class InverseKinematics:
    """Leg IK with preallocated buffers; ``q_d``, ``v_d``, ``a_d`` are overwritten per solve.

    Args:
        robot: the robot model.
        config: settings.

    Raises (from :meth:`solve`):
        UnreachableFootError: a foot target that no leg posture reaches.
    """

    def __init__(
        self, robot: RobotModel, config: InverseKinematicsConfig = InverseKinematicsConfig()
    ) -> None:
        self.robot, self.config = robot, config
        self.legs = tuple(LegKinematics.from_robot_model(robot, leg) for leg in rd.LEG_NAMES)
        leg_q = np.array(
            [
                robot.joint_q_index(f"{leg}_{part}_joint")
                for leg in rd.LEG_NAMES
                for part in _LEG_JOINTS
            ]
        )
        leg_v = np.array(
            [
                robot.joint_v_index(f"{leg}_{part}_joint")
                for leg in rd.LEG_NAMES
                for part in _LEG_JOINTS
            ]
        )
        self.leg_q, self.leg_v = as_slice(leg_q), as_slice(leg_v)
        self.arm_q = np.array([robot.joint_q_index(n) for n in ARM_FOLDED])
        self.arm_folded = np.array(list(ARM_FOLDED.values()))
        self.passive_q = np.array(
            [
                robot.joint_q_index(n)
                for n in robot.joint_names
                if n not in robot.actuated_joint_names
            ]
        )
        self.q_d = robot.standing_configuration()
        self.v_d = np.zeros(robot.nv)
        self.a_d = np.zeros(robot.nv)
        self._damping = config.damping_rates**2  # [m^2]

    def reset(self, q: np.ndarray) -> None:
        """Start q_d (nq,) from configuration q (the closed form needs no warm start)."""
        self.q_d[:] = q
        self.q_d[self.arm_q] = self.arm_folded

    def solve(self, reference: WholeBodyReference, q: np.ndarray) -> None:
        """Fill ``q_d`` (nq,), ``v_d`` (nv,), ``a_d`` (nv,) for the reference.

        Args:
            reference: base and foot references.
            q: measured configuration (nq,), for the passive wheel's angle.

        The arm's references (all but the wheel) are ``ARM_FOLDED`` with zero rate.

        Raises:
            UnreachableFootError: a foot target that no leg posture reaches.
        """
        rotation = reference.rotation_base_to_world
        q_d = self.q_d
        q_d[:3] = reference.position_base_in_world
        q_d[3:7] = pin.Quaternion(rotation).coeffs()
        q_d[self.arm_q] = self.arm_folded
        q_d[self.passive_q] = q[self.passive_q]
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation.tolist()
        ox, oy, oz = reference.position_base_in_world.tolist()
        # Base velocity and its derivative in the base frame (R^T of the world references).
        x, y, z = reference.velocity_base_in_world.tolist()
        vx, vy, vz = (
            r00 * x + r10 * y + r20 * z,
            r01 * x + r11 * y + r21 * z,
            r02 * x + r12 * y + r22 * z,
        )
        x, y, z = reference.angular_velocity_base_in_world.tolist()
        wx, wy, wz = (
            r00 * x + r10 * y + r20 * z,
            r01 * x + r11 * y + r21 * z,
            r02 * x + r12 * y + r22 * z,
        )
        x, y, z = reference.acceleration_base_in_world.tolist()
        ax = r00 * x + r10 * y + r20 * z - (wy * vz - wz * vy)
        ay = r01 * x + r11 * y + r21 * z - (wz * vx - wx * vz)
        az = r02 * x + r12 * y + r22 * z - (wx * vy - wy * vx)
        feed_forward, damping = self.config.acceleration_feed_forward, self._damping
        angles: list[float] = []
        rates: list[float] = []
        accelerations: list[float] = []
        for leg, target, velocity, acceleration in zip(
            self.legs,
            reference.position_feet_in_world.tolist(),
            reference.velocity_feet_in_world.tolist(),
            reference.acceleration_feet_in_world.tolist(),
            strict=True,
        ):
            x, y, z = target[0] - ox, target[1] - oy, target[2] - oz
            q1, q2, q3 = leg.inverse(
                r00 * x + r10 * y + r20 * z,
                r01 * x + r11 * y + r21 * z,
                r02 * x + r12 * y + r22 * z,
            )
            angles += (q1, q2, q3)
            points = leg.points(q1, q2, q3)
            px, py, pz = points[4]
            j1, j2, j3 = leg.jacobian(points)
            k1, k2, k3 = _damped_pseudo_inverse(j1, j2, j3, damping)
            # Leg rates: R^T pdot_ref - v_b - omega x p.
            x, y, z = velocity
            x, y, z = (
                r00 * x + r10 * y + r20 * z - vx - (wy * pz - wz * py),
                r01 * x + r11 * y + r21 * z - vy - (wz * px - wx * pz),
                r02 * x + r12 * y + r22 * z - vz - (wx * py - wy * px),
            )
            d1 = k1[0] * x + k1[1] * y + k1[2] * z
            d2 = k2[0] * x + k2[1] * y + k2[2] * z
            d3 = k3[0] * x + k3[1] * y + k3[2] * z
            rates += (d1, d2, d3)
            if not feed_forward:
                continue
            # Leg accelerations: u = v_b + omega x p + 2 J qdot, then the right-hand side.
            ux = vx + (wy * pz - wz * py) + 2.0 * (j1[0] * d1 + j2[0] * d2 + j3[0] * d3)
            uy = vy + (wz * px - wx * pz) + 2.0 * (j1[1] * d1 + j2[1] * d2 + j3[1] * d3)
            uz = vz + (wx * py - wy * px) + 2.0 * (j1[2] * d1 + j2[2] * d2 + j3[2] * d3)
            bx, by, bz = leg.bias_acceleration(points, (d1, d2, d3))
            x, y, z = acceleration
            x, y, z = (
                r00 * x + r10 * y + r20 * z - ax - (wy * uz - wz * uy) - bx,
                r01 * x + r11 * y + r21 * z - ay - (wz * ux - wx * uz) - by,
                r02 * x + r12 * y + r22 * z - az - (wx * uy - wy * ux) - bz,
            )
            accelerations += (
                k1[0] * x + k1[1] * y + k1[2] * z,
                k2[0] * x + k2[1] * y + k2[2] * z,
                k3[0] * x + k3[1] * y + k3[2] * z,
            )
        q_d[self.leg_q] = angles
        v_d = self.v_d
        v_d[:6] = (vx, vy, vz, wx, wy, wz)
        v_d[self.leg_v] = rates
        if feed_forward:
            a_d = self.a_d
            a_d[:3] = (ax, ay, az)
            a_d[self.leg_v] = accelerations


Vector = tuple[float, float, float]


def _damped_pseudo_inverse(
    j1: Vector, j2: Vector, j3: Vector, damping: float
) -> tuple[Vector, Vector, Vector]:
    """Rows of :math:`J^\\top (J J^\\top + \\lambda^2 I)^{-1}` for J = [j1 j2 j3] (columns)."""
    n00 = j1[0] * j1[0] + j2[0] * j2[0] + j3[0] * j3[0] + damping
    n01 = j1[0] * j1[1] + j2[0] * j2[1] + j3[0] * j3[1]
    n02 = j1[0] * j1[2] + j2[0] * j2[2] + j3[0] * j3[2]
    n11 = j1[1] * j1[1] + j2[1] * j2[1] + j3[1] * j3[1] + damping
    n12 = j1[1] * j1[2] + j2[1] * j2[2] + j3[1] * j3[2]
    n22 = j1[2] * j1[2] + j2[2] * j2[2] + j3[2] * j3[2] + damping
    # Inverse of the symmetric N by its adjugate.
    a00, a01, a02 = n11 * n22 - n12 * n12, n02 * n12 - n01 * n22, n01 * n12 - n02 * n11
    a11, a12, a22 = n00 * n22 - n02 * n02, n01 * n02 - n00 * n12, n00 * n11 - n01 * n01
    scale = 1.0 / (n00 * a00 + n01 * a01 + n02 * a02)
    a00, a01, a02, a11, a12, a22 = (
        a00 * scale,
        a01 * scale,
        a02 * scale,
        a11 * scale,
        a12 * scale,
        a22 * scale,
    )
    # Row k is (N^-1 j_k)^T.
    return (
        (
            a00 * j1[0] + a01 * j1[1] + a02 * j1[2],
            a01 * j1[0] + a11 * j1[1] + a12 * j1[2],
            a02 * j1[0] + a12 * j1[1] + a22 * j1[2],
        ),
        (
            a00 * j2[0] + a01 * j2[1] + a02 * j2[2],
            a01 * j2[0] + a11 * j2[1] + a12 * j2[2],
            a02 * j2[0] + a12 * j2[1] + a22 * j2[2],
        ),
        (
            a00 * j3[0] + a01 * j3[1] + a02 * j3[2],
            a01 * j3[0] + a11 * j3[1] + a12 * j3[2],
            a02 * j3[0] + a12 * j3[1] + a22 * j3[2],
        ),
    )
