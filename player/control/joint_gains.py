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

    kp: float = 40.0  # [N m / rad] rotary joints
    kd: float = 1.0  # [N m s / rad]
    kp_linear: float = 2000.0  # [N / m] the lead-screw extension
    kd_linear: float = 50.0  # [N s / m]

    def vectors(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kd), each (n_act,) in ``actuated_joint_names`` order."""
        linear = linear_joint_mask(robot)
        return (
            np.where(linear, self.kp_linear, self.kp),
            np.where(linear, self.kd_linear, self.kd),
        )


def linear_joint_mask(robot: RobotModel) -> np.ndarray:
    """(n_act,) bool, True for the prismatic actuated joints."""
    return np.array(
        [
            robot.model.joints[robot.model.getJointId(name)].shortname().startswith("JointModelP")
            for name in robot.actuated_joint_names
        ]
    )
