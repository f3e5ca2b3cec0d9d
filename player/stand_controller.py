"""Standing still: joint PD about a posture plus the torques that hold it against gravity.

.. math::

    \\tau = \\tau_g(q_0) + K_p (q_0 - q) - K_d \\dot q,
    \\qquad \\tau_g = (g(q_0) - J_c^\\top f)_{\\text{act}},
    \\quad f = \\arg\\min \\|f\\|^2 \\ \\text{s.t.}\\ g_b(q_0) = J_{c,b}^\\top f

with f (12,) [N] the four foot forces and the subscript b the six floating-base rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel


@dataclass(frozen=True, slots=True)
class StandGains:
    """Joint PD gains of the stand controller."""

    kp: float = 80.0  # [N m / rad] rotary joints
    kd: float = 2.0  # [N m s / rad]
    kp_linear: float = 2000.0  # [N / m] the lead-screw extension
    kd_linear: float = 50.0  # [N s / m]


def static_gravity_torques(
    robot: RobotModel, q: np.ndarray, feet: tuple[str, ...] | None = None
) -> np.ndarray:
    """Motor torques (n_act,) [N m or N] that hold configuration q still on point feet.

    Args:
        robot: the robot model.
        q: configuration (nq,), pinocchio order.
        feet: the foot frames in contact (default: all four).
    """
    feet = robot.foot_frames if feet is None else feet
    data = robot.model.createData()
    gravity = pin.computeGeneralizedGravity(robot.model, data, q)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    J = np.vstack(
        [
            pin.getFrameJacobian(
                robot.model, data, robot.frame_id(f), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )[:3]
            for f in feet
        ]
    )
    forces = np.linalg.lstsq(J[:, :6].T, gravity[:6], rcond=None)[0]
    return (gravity - J.T @ forces)[robot.actuated_v_indices]


@dataclass
class StandController:
    """Holds the actuated joints at ``q_ref`` with gravity feed-forward.

    Args:
        robot: the robot model.
        q_ref: configuration (nq,) to hold.
        gains: PD gains.
    """

    robot: RobotModel
    q_ref: np.ndarray
    gains: StandGains = StandGains()

    def __post_init__(self) -> None:
        self.tau_ff = static_gravity_torques(self.robot, self.q_ref)
        linear = np.array(
            [
                self.robot.model.joints[self.robot.model.getJointId(n)]
                .shortname()
                .startswith("JointModelP")
                for n in self.robot.actuated_joint_names
            ]
        )
        self.kp = np.where(linear, self.gains.kp_linear, self.gains.kp)
        self.kd = np.where(linear, self.gains.kd_linear, self.gains.kd)
        self.joints_ref = self.q_ref[7:][self.robot.actuated_v_indices - 6]
        self._tau = np.zeros_like(self.tau_ff)

    def torques(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (n_act,) for state (q, v) in pinocchio order; reuses one buffer."""
        index = self.robot.actuated_v_indices - 6
        np.subtract(self.joints_ref, q[7:][index], out=self._tau)
        self._tau *= self.kp
        self._tau -= self.kd * v[6:][index]
        self._tau += self.tau_ff
        return self._tau
