"""An edited robot model for the gait tests: legs that are not the A1's."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from models import RobotModel
from models.robot_description import LEG_NAMES


def stretched_robot() -> RobotModel:
    """A fresh A1 model edited in place, to tell numbers read from the model from retyped ones.

    Every leg: hips at (1.1 x, 1.2 y) of the A1's, thigh 0.25 m, calf 0.3 m, knee bend in
    [0.5, 2.5] rad, hip roll in [-0.6, 0.7] rad (0.6 rad symmetric), foot spheres 0.03 m.
    """
    robot = RobotModel()
    model = robot.model
    for leg in LEG_NAMES:
        hip_id = model.getJointId(f"{leg}_hip_joint")
        hip = model.jointPlacements[hip_id].translation.copy()
        model.jointPlacements[hip_id] = pin.SE3(np.eye(3), hip * [1.1, 1.2, 1.0])
        calf_id = model.getJointId(f"{leg}_calf_joint")
        model.jointPlacements[calf_id] = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.25]))
        foot_id = model.getFrameId(f"{leg}_foot")
        model.frames[foot_id].placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.3]))
        lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        calf, roll = model.joints[calf_id].idx_q, model.joints[hip_id].idx_q
        lower[calf], upper[calf] = -2.5, -0.5
        lower[roll], upper[roll] = -0.6, 0.7  # asymmetric: the smaller side bounds it
        model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    for geometry in robot.collision_model.geometryObjects:
        if geometry.name.endswith("_foot_0"):
            geometry.geometry.radius = 0.03
    return robot
