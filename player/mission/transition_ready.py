"""``TransitionReadyPose``: where a transition starts, read from the library entry itself.

The pose the robot must reach before a transition (base x, y, yaw and the arm's
pre-motion joints) is the first knot of the library entry played at that manway, mapped
into the tray's heading. The player never retypes it (trajopt's pre-motion arm pose is
not importable here, and the entry is the truth the motion was optimised from).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw


@dataclass(frozen=True, slots=True)
class TransitionReadyPose:
    """The start of one transition through one manway, world frame.

    Attributes:
        position_base_in_world: [m] (2,) base x-y.
        yaw_base_in_world: [rad] base heading.
        arm_joints: joint name -> [rad or m] the arm's joints at the start.
        configuration: (nq,) the whole first knot (pinocchio conventions).
    """

    position_base_in_world: np.ndarray
    yaw_base_in_world: float
    arm_joints: dict[str, float]
    configuration: np.ndarray


def transition_ready_pose(
    robot: RobotModel, column: ColumnGeometry, trajectory: library.Trajectory, tray_index: int
) -> TransitionReadyPose:
    """The first knot of ``trajectory`` (as loaded, manway frame) at tray ``tray_index``."""
    q = library.trajectory_in_world(trajectory, column, tray_index).q[0].copy()
    arm = {
        name: float(q[robot.joint_q_index(name)])
        for name in robot.joint_names
        if name.startswith("arm")
    }
    return TransitionReadyPose(
        position_base_in_world=q[:2].copy(),
        yaw_base_in_world=yaw_from_xyzw(q[3:7]),
        arm_joints=arm,
        configuration=q,
    )
