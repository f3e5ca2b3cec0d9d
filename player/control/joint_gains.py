"""Joint-space PD gains with units, and their expansion to per-joint vectors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.robot_model import RobotModel


@dataclass(frozen=True, slots=True)
class JointGains:
    """Torque PD gains of the actuated joints; the arm's lead screw is linear.

    Used for the impedance law of the whole-body controller and for the transition mode.
    """

    kp: float = 40.0  # [N m / rad] rotary joints (legs, and the arm unless kp_arm is set)
    kd: float = 1.0  # [N m s / rad]
    kp_linear: float = 2000.0  # [N / m] the lead-screw extension
    kd_linear: float = 50.0  # [N s / m]
    kp_arm: float | None = None  # [N m / rad] the arm's rotary joints; None: same as kp
    kd_arm: float | None = None  # [N m s / rad]; None: same as kd

    def vectors(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kd), each (n_act,) in ``actuated_joint_names`` order."""
        linear = linear_joint_mask(robot)
        arm = np.array([name.startswith("arm") for name in robot.actuated_joint_names])
        kp_arm = self.kp if self.kp_arm is None else self.kp_arm
        kd_arm = self.kd if self.kd_arm is None else self.kd_arm
        return (
            np.where(linear, self.kp_linear, np.where(arm, kp_arm, self.kp)),
            np.where(linear, self.kd_linear, np.where(arm, kd_arm, self.kd)),
        )


def linear_joint_mask(robot: RobotModel) -> np.ndarray:
    """(n_act,) bool, True for the prismatic actuated joints."""
    return np.array(
        [
            robot.model.joints[robot.model.getJointId(name)].shortname().startswith("JointModelP")
            for name in robot.actuated_joint_names
        ]
    )
