"""``DepthCamera``: the optional depth-camera capability of a backend.

Perception takes what this gives (an image and the intrinsics) and the camera pose that
the player computes from its own robot state, never a simulator.
"""

from __future__ import annotations

import abc

import numpy as np

from player.perception.camera_intrinsics import CameraIntrinsics


class DepthCamera(abc.ABC):
    """A depth camera on the robot, mounted at the robot model's ``camera_frame``.

    Attributes:
        intrinsics: pinhole intrinsics of the images.
    """

    intrinsics: CameraIntrinsics

    @abc.abstractmethod
    def latest_image(self) -> np.ndarray:
        """The latest depth image (height, width) [m] along the optical axis, 0 if missing.

        Raises:
            SensorError: the camera failed.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the camera."""
