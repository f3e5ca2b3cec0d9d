"""``InverseKinematics``: joint references q^d, v^d, a^d from base and foot references.

The base part of q^d is the reference pose itself; the arm is held at ``ARM_FOLDED`` and
the passive wheel where it is. Each leg's three joints then solve
:math:`p_i(q^d) = p_i^{ref}` by damped least squares on the leg block
:math:`J_i^{leg}` (3, 3) of the foot's LOCAL_WORLD_ALIGNED Jacobian, warm-started from the
previous tick's solution:

.. math::

    \\Delta q_i = (J_i^{leg\\top} J_i^{leg} + \\lambda^2 I)^{-1} J_i^{leg\\top}
    (p_i^{ref} - p_i(q^d)).

Velocities and accelerations follow from :math:`\\dot p_i = J_i v` and
:math:`\\ddot p_i = J_i \\dot v + \\dot J_i v` with the base rows given:
:math:`J_i^{leg} \\dot q_i = \\dot p_i^{ref} - J_i^{base} v_b` and
:math:`J_i^{leg} \\ddot q_i = \\ddot p_i^{ref} - J_i^{base} \\dot v_b - \\dot J_i v`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import robot_description as rd
from models.robot_model import ARM_FOLDED, RobotModel
from player.control.reference import N_FEET, WholeBodyReference

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_LEG_JOINTS = ("hip", "thigh", "calf")


@dataclass(frozen=True, slots=True)
class InverseKinematicsConfig:
    """Settings of the leg inverse kinematics."""

    damping: float = 5e-3  # [m] lambda of the damped least squares of the position steps
    damping_rates: float = 1e-4  # [m] lambda of the velocity and acceleration solves
    iterations: int = 3  # most Newton steps per tick
    tolerance: float = 1e-6  # [m] stop when every foot is this close to its target
    single_step_below: float = 3e-4  # [m] one last step from an error this small suffices
    acceleration_feed_forward: bool = True  # compute a^d (else a^d = 0)


class InverseKinematics:
    """Leg IK with preallocated buffers; ``q_d``, ``v_d``, ``a_d`` are overwritten per solve.

    Args:
        robot: the robot model.
        config: settings.
    """

    def __init__(
        self, robot: RobotModel, config: InverseKinematicsConfig = InverseKinematicsConfig()
    ) -> None:
        self.robot, self.config = robot, config
        self.model, self.data = robot.model, robot.model.createData()
        self.foot_ids = tuple(robot.frame_id(f) for f in robot.foot_frames)
        self.leg_v = np.array(
            [
                [robot.joint_v_index(f"{leg}_{part}_joint") for part in _LEG_JOINTS]
                for leg in rd.LEG_NAMES
            ]
        )
        self.leg_q = np.array(
            [
                [robot.joint_q_index(f"{leg}_{part}_joint") for part in _LEG_JOINTS]
                for leg in rd.LEG_NAMES
            ]
        )
        self.arm_q = np.array([robot.joint_q_index(n) for n in ARM_FOLDED])
        self.arm_folded = np.array(list(ARM_FOLDED.values()))
        self.passive_q = np.array(
            [
                robot.joint_q_index(n)
                for n in robot.joint_names
                if n not in robot.actuated_joint_names
            ]
        )
        self.q_lower = robot.model.lowerPositionLimit.copy()
        self.q_upper = robot.model.upperPositionLimit.copy()
        self.q_d = robot.standing_configuration()
        self.v_d = np.zeros(robot.nv)
        self.a_d = np.zeros(robot.nv)
        # [m] target minus reached at the last evaluation (before a final small step, if any)
        self.error_feet = np.zeros((N_FEET, 3))
        self._foot_jacobians = np.zeros((N_FEET, 3, robot.nv))
        self._leg_index = (
            np.arange(N_FEET)[:, None, None],
            np.arange(3)[None, :, None],
            self.leg_v[:, None, :],
        )
        self._leg_jacobians = np.zeros((N_FEET, 3, 3))
        self._normal = np.zeros((N_FEET, 3, 3))
        self._inverse = np.zeros((N_FEET, 3, 3))
        self._column = np.zeros((N_FEET, 3, 1))
        self._rhs = np.zeros((N_FEET, 3))
        self._damping_steps = np.eye(3) * config.damping**2
        self._damping_rates = np.eye(3) * config.damping_rates**2
        self._zero = np.zeros(robot.nv)

    def reset(self, q: np.ndarray) -> None:
        """Warm start the next solve from configuration q (nq,)."""
        self.q_d[:] = q

    def _jacobians(self) -> None:
        """Foot Jacobians (LOCAL_WORLD_ALIGNED, linear rows) and positions at q_d."""
        model, data, jacobians = self.model, self.data, self._foot_jacobians
        pin.computeJointJacobians(model, data, self.q_d)
        pin.updateFramePlacements(model, data)
        for i, frame in enumerate(self.foot_ids):
            jacobians[i] = pin.getFrameJacobian(model, data, frame, _LWA)[:3]
            self.error_feet[i] = data.oMf[frame].translation
        self._leg_jacobians[:] = jacobians[self._leg_index]

    def _damped_inverse(self, damping: np.ndarray) -> None:
        """``_inverse`` (4, 3, 3) = J^T (J J^T + lambda^2 I)^-1 of each leg block."""
        legs = self._leg_jacobians
        np.matmul(legs, legs.transpose(0, 2, 1), out=self._normal)
        self._normal += damping
        np.matmul(legs.transpose(0, 2, 1), np.linalg.inv(self._normal), out=self._inverse)

    def _apply_inverse(self, rhs: np.ndarray, out: np.ndarray) -> None:
        """out (4, 3) = ``_inverse`` applied to rhs (4, 3) leg by leg."""
        np.matmul(self._inverse, rhs[:, :, None], out=self._column)
        out[:] = self._column[:, :, 0]

    def solve(self, reference: WholeBodyReference, q: np.ndarray) -> None:
        """Fill ``q_d`` (nq,), ``v_d`` (nv,), ``a_d`` (nv,) for the reference.

        Args:
            reference: base and foot references.
            q: measured configuration (nq,), for the passive wheel's angle.

        The arm's references (all but the wheel) are ``ARM_FOLDED`` with zero rate.
        """
        rotation = reference.rotation_base_to_world
        self.q_d[:3] = reference.position_base_in_world
        self.q_d[3:7] = pin.Quaternion(rotation).coeffs()
        self.q_d[self.arm_q] = self.arm_folded
        self.q_d[self.passive_q] = q[self.passive_q]
        step, cfg = self._rhs, self.config
        fresh = False  # _inverse holds the rates' inverse at the current Jacobians
        for _ in range(cfg.iterations):
            self._jacobians()
            np.subtract(reference.position_feet_in_world, self.error_feet, out=self.error_feet)
            largest = np.abs(self.error_feet).max()
            if largest < cfg.tolerance:
                break
            # From a small error one Newton step leaves O(error^2): take it with the rates'
            # (light) damping and reuse those Jacobians, one step stale, for v^d and a^d.
            last = largest < cfg.single_step_below
            self._damped_inverse(self._damping_rates if last else self._damping_steps)
            self._apply_inverse(self.error_feet, step)
            self.q_d[self.leg_q] += step
            np.minimum(np.maximum(self.q_d, self.q_lower, out=self.q_d), self.q_upper, out=self.q_d)
            if last:
                fresh = True
                break
        else:
            self._jacobians()
            np.subtract(reference.position_feet_in_world, self.error_feet, out=self.error_feet)
        # Velocities: base from the reference, legs from the foot velocities.
        v_d = self.v_d
        v_d[:3] = rotation.T @ reference.velocity_base_in_world
        v_d[3:6] = rotation.T @ reference.angular_velocity_base_in_world
        if not fresh:
            self._damped_inverse(self._damping_rates)
        np.matmul(self._foot_jacobians[:, :, :6], v_d[:6], out=step)
        np.subtract(reference.velocity_feet_in_world, step, out=step)
        self._apply_inverse(step, step)
        v_d[self.leg_v] = step
        self.a_d[:] = 0.0
        if self.config.acceleration_feed_forward:
            self._accelerations(reference)

    def _accelerations(self, reference: WholeBodyReference) -> None:
        """a^d: base linear acceleration from the reference, legs from the foot accelerations."""
        model, data, a_d, v_d = self.model, self.data, self.a_d, self.v_d
        rotation = reference.rotation_base_to_world
        # d/dt of the base-frame velocity: R^T a - omega x v.
        a_d[:3] = rotation.T @ reference.acceleration_base_in_world
        (wx, wy, wz), (vx, vy, vz) = v_d[3:6], v_d[:3]
        a_d[0] -= wy * vz - wz * vy
        a_d[1] -= wz * vx - wx * vz
        a_d[2] -= wx * vy - wy * vx
        pin.forwardKinematics(model, data, self.q_d, v_d, self._zero)
        step = self._rhs
        for i, frame in enumerate(self.foot_ids):
            step[i] = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear
        step += self._foot_jacobians[:, :, :6] @ a_d[:6]
        np.subtract(reference.acceleration_feet_in_world, step, out=step)
        self._apply_inverse(step, step)
        a_d[self.leg_v] = step
