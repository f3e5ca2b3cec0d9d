"""The depth camera's pose from the robot's configuration (what the player knows)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel


def transform_camera_to_world(
    robot: RobotModel, q: np.ndarray, data: pin.Data | None = None
) -> np.ndarray:
    """Homogeneous transform (4, 4) from the camera's optical frame to the world.

    Args:
        robot: the robot model; its ``camera_frame`` is the optical frame.
        q: configuration (nq,), pinocchio conventions.
        data: pinocchio data to reuse (one is made if omitted).
    """
    data = robot.model.createData() if data is None else data
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return data.oMf[robot.frame_id(robot.camera_frame)].homogeneous.copy()
