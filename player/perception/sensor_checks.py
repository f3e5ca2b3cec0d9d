"""Validation of the perception inputs: the depth image and the camera's pose."""

from __future__ import annotations

import numpy as np

from player.exceptions import SensorError


def checked_depth_image(depth: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The depth image [m] as float64, or :class:`SensorError` naming what is wrong.

    Missing pixels (0 or NaN) are allowed; an empty image, a wrong ``(height, width)``,
    a non-float dtype, and infinite or negative depths are not.
    """
    image = np.asarray(depth)
    if image.size == 0:
        raise SensorError("depth image is empty")
    if image.shape != shape:
        raise SensorError(f"depth image has shape {image.shape}, the camera makes {shape}")
    if not np.issubdtype(image.dtype, np.floating):
        raise SensorError(f"depth image has dtype {image.dtype}, expected float metres")
    bad = np.isinf(image) | (image < 0.0)
    if bad.any():
        row, column = (int(k) for k in np.argwhere(bad)[0])
        raise SensorError(
            f"depth pixel ({row}, {column}) is {image[row, column]}: "
            f"{int(bad.sum())} pixels are infinite or negative"
        )
    return image.astype(float)


def checked_camera_pose(transform: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (3, 3) and position (3,) [m] of a camera-to-world transform (4, 4).

    Raises:
        SensorError: the transform is not finite, not (4, 4), or its rotation block is not
            a proper rotation (to 1e-6).
    """
    matrix = np.asarray(transform, dtype=float)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise SensorError(
            f"camera pose must be a finite (4, 4) transform, got shape {matrix.shape}"
        )
    rotation = matrix[:3, :3]
    if np.abs(rotation.T @ rotation - np.eye(3)).max() > 1e-6 or np.linalg.det(rotation) < 0.0:
        raise SensorError("camera pose's rotation block is not a rotation matrix")
    return rotation, matrix[:3, 3]
