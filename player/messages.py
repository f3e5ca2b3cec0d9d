"""Typed messages passed between the player's parts (frozen, slotted, numpy arrays)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class RobotState:
    """Measured state of the robot, pinocchio conventions.

    Attributes:
        time: [s] since the backend's reset.
        q: configuration (nq,): base position [m] in world, base quaternion xyzw, joints.
        v: velocity (nv,): base linear [m/s] and angular [rad/s] velocity in the base frame,
            joint rates.
    """

    time: float
    q: np.ndarray
    v: np.ndarray


@dataclass(frozen=True, slots=True)
class MotorCommand:
    """Torques for the motors, in ``RobotModel.actuated_joint_names`` order [N m or N]."""

    tau: np.ndarray
