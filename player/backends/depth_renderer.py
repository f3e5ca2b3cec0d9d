"""``DepthRenderer``: clean depth images from a MuJoCo camera, rendered offscreen.

Rendering needs an OpenGL context; on a machine without a display set ``MUJOCO_GL=egl``
(with Mesa's ``libegl1`` and ``libgl1-mesa-dri``) before ``mujoco`` is first imported.
The image holds the depth along the optical axis [m] (not the range along the ray);
noise and missing pixels are added by :class:`player.perception.DepthNoiseModel`.

MuJoCo cameras look along their -z axis with y up; the optical frame (z forward, x right,
y down) is that frame turned by pi about x.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from player.exceptions import SensorError
from player.perception.camera_intrinsics import CameraIntrinsics

_MUJOCO_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])


class DepthRenderer:
    """Renders one MuJoCo camera's depth image at its own resolution.

    Args:
        model: the compiled scene.
        camera: name of the camera (default the robot's ``depth_camera``).

    Raises:
        SensorError: the camera does not exist or no OpenGL context can be made.
    """

    def __init__(self, model: mujoco.MjModel, camera: str = "depth_camera") -> None:
        try:
            self.camera_id = model.camera(camera).id
        except KeyError:
            raise SensorError(f"the MuJoCo model has no camera named {camera!r}") from None
        width, height = (int(n) for n in model.cam_resolution[self.camera_id])
        self.intrinsics = CameraIntrinsics.from_fovy(
            width, height, math.radians(float(model.cam_fovy[self.camera_id]))
        )
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as error:  # the GL back-ends raise a variety of types
            raise SensorError(
                f"cannot create an offscreen OpenGL context for the depth "
                f"camera ({error}); set MUJOCO_GL=egl and install libegl1 "
                "and libgl1-mesa-dri"
            ) from error
        self._renderer.enable_depth_rendering()
        self._buffer = np.empty(self.intrinsics.shape, dtype=np.float32)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The clean depth image (height, width) [m] for the kinematics in ``data``.

        ``data`` must be up to date (after ``mj_forward`` or ``mj_step``). The returned
        array is a fresh copy.
        """
        self._renderer.update_scene(data, camera=self.camera_id)
        self._renderer.render(out=self._buffer)
        return self._buffer.copy()

    def transform_camera_to_world(self, data: mujoco.MjData) -> np.ndarray:
        """Homogeneous transform (4, 4) from the optical frame to the world, from ``data``."""
        transform = np.eye(4)
        transform[:3, :3] = data.cam_xmat[self.camera_id].reshape(3, 3) @ _MUJOCO_TO_OPTICAL
        transform[:3, 3] = data.cam_xpos[self.camera_id]
        return transform

    def close(self) -> None:
        """Release the OpenGL context."""
        self._renderer.close()
