"""The robot's contact points: where a foot or the roller wheel touches a plate.

Each is a frame's origin moved down along world z by a radius: the foot spheres' centres
less the foot radius, the wheel's axle less the wheel radius (the lowest point of a
wheel whose axle is horizontal). The names are the library's contact names
(``FL_foot`` ... ``wheel_contact``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from models import robot_description as rd
from models.robot_model import RobotModel

WHEEL_BODY_FRAME = "arm_wheel"  # origin on the wheel's axle
CONTACT_POINTS: dict[str, tuple[str, float]] = {  # name -> (frame, drop along world z [m])
    **{foot: (foot, rd.FOOT_RADIUS) for foot in rd.FOOT_FRAMES},
    rd.WHEEL_CONTACT_FRAME: (WHEEL_BODY_FRAME, rd.WHEEL_RADIUS),
}


def contact_points_in_world(
    robot: RobotModel, q: np.ndarray, names: tuple[str, ...], data: pin.Data | None = None
) -> np.ndarray:
    """World positions (len(names), 3) [m] of the named contact points at configuration q."""
    data = robot.model.createData() if data is None else data
    pin.framesForwardKinematics(robot.model, data, q)
    points = np.empty((len(names), 3))
    for i, name in enumerate(names):
        frame, drop = CONTACT_POINTS[name]
        points[i] = data.oMf[robot.frame_id(frame)].translation
        points[i, 2] -= drop
    return points
