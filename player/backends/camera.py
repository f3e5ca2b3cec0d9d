"""``DepthCamera``: the optional depth-camera capability of a backend.

Perception takes what this gives (an image and the intrinsics) and the camera pose that
the player computes from its own robot state, never a simulator.
"""

from __future__ import annotations

import abc

import numpy as np

from models.robot_model import RobotModel
from player.perception.camera_intrinsics import CameraIntrinsics
from player.perception.camera_pose import transform_camera_to_world


class DepthCamera(abc.ABC):
    """A depth camera on the robot, mounted at the robot model's ``camera_frame``.

    Attributes:
        robot: the robot model that carries it.
        intrinsics: pinhole intrinsics of the images.
    """

    robot: RobotModel
    intrinsics: CameraIntrinsics

    def transform_camera_to_world(self, q: np.ndarray) -> np.ndarray:
        """Homogeneous transform (4, 4) from the optical frame to the world, from the robot
        configuration ``q`` (nq,) the player believes (not from the simulator)."""
        return transform_camera_to_world(self.robot, q)

    @abc.abstractmethod
    def latest_image(self) -> np.ndarray:
        """The latest depth image (height, width) [m] along the optical axis, 0 if missing.

        Raises:
            SensorError: the camera failed.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the camera."""
