"""``MujocoDepthCamera``: the robot's depth camera rendered by MuJoCo, with sensor noise."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from models.robot_model import RobotModel
from player.backends.camera import DepthCamera
from player.backends.depth_noise import DepthNoiseModel
from player.backends.depth_renderer import DepthRenderer
from player.perception.camera_intrinsics import CameraIntrinsics


class MujocoDepthCamera(DepthCamera):
    """Noisy depth images (Kinect-class noise) of the scene's ``depth_camera``.

    The OpenGL context is made on the first image, so a backend that never looks needs
    none.

    Args:
        robot: the robot model (its ``camera_frame`` names the MuJoCo camera).
        model: the compiled scene.
        data: the simulation data rendered.
        seed: seed of the noise.
    """

    def __init__(
        self, robot: RobotModel, model: mujoco.MjModel, data: mujoco.MjData, seed: int = 0
    ) -> None:
        self.robot = robot
        self._model, self._data, self._seed = model, data, seed
        self._camera = robot.camera_frame
        camera_id = model.camera(self._camera).id
        width, height = (int(n) for n in model.cam_resolution[camera_id])
        self.intrinsics = CameraIntrinsics.from_fovy(
            width, height, math.radians(float(model.cam_fovy[camera_id]))
        )
        self._renderer: DepthRenderer | None = None
        self._noise = DepthNoiseModel(self.intrinsics, seed=seed)

    def latest_image(self) -> np.ndarray:
        return self._noise.apply(self.capture())

    def capture(self) -> np.ndarray:
        """The clean render (height, width) [m] of the current simulation state."""
        if self._renderer is None:
            self._renderer = DepthRenderer(self._model, self._camera)
        return self._renderer.render(self._data)

    def image_model(self) -> DepthNoiseModel:
        """The sensor's noise (:class:`DepthNoiseModel`), seeded by the backend's seed."""
        return self._noise

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
