"""``DepthCamera``: the optional depth-camera capability of a backend.

Perception takes what this gives (an image and the intrinsics) and the camera pose that
the player computes from its own robot state, never a simulator.
"""

from __future__ import annotations

import abc
from typing import Protocol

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

    def capture(self) -> np.ndarray:
        """The latest raw frame (height, width), which :meth:`image_model` turns into the
        depth image; cheap, so a detector in another process can do the rest.

        Raises:
            SensorError: the camera failed.
        """
        return self.latest_image()

    def image_model(self) -> ImageModel | None:
        """What turns :meth:`capture` into :meth:`latest_image` (a simulator's sensor noise),
        picklable so that it may run in another process; None when the frame is the image.
        It carries its own random draws: a caller that uses it should take every image
        through it."""
        return None

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the camera."""


class ImageModel(Protocol):
    """Turns a camera's raw frame into its depth image [m] (e.g. a simulator's noise)."""

    def apply(self, raw: np.ndarray) -> np.ndarray:
        """The depth image (height, width) [m] of the raw frame."""
        ...
