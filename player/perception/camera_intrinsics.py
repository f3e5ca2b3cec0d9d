"""``CameraIntrinsics``: the pinhole model of a depth camera, and back-projection.

Pixel ``(row v, column u)`` of a depth image with value ``z`` [m] (the depth along the
optical axis, as MuJoCo and the Kinect SDKs report it) is the point

.. math::

    p = z \\left(\\frac{u - c_x}{f_x},\\ \\frac{v - c_y}{f_y},\\ 1\\right)

in the optical frame (z forward, x right, y down in the image), with pixel indices
counted from the top-left pixel's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a camera without distortion.

    Attributes:
        width: [px] image columns.
        height: [px] image rows.
        fx: [px] focal length along the image columns.
        fy: [px] focal length along the image rows.
        cx: [px] principal point, column index (``(width - 1) / 2`` for a centred one).
        cy: [px] principal point, row index.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy: float) -> CameraIntrinsics:
        """Square pixels and a centred principal point, as MuJoCo renders.

        Args:
            width: [px] image columns.
            height: [px] image rows.
            fovy: [rad] full vertical field of view.
        """
        focal = 0.5 * height / math.tan(0.5 * fovy)
        return cls(width, height, focal, focal, 0.5 * (width - 1), 0.5 * (height - 1))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` [px] of the images this camera makes."""
        return (self.height, self.width)

    def ray_directions(self) -> np.ndarray:
        """Directions (height, width, 3) of every pixel's ray with unit z, optical frame."""
        u = (np.arange(self.width) - self.cx) / self.fx
        v = (np.arange(self.height) - self.cy) / self.fy
        rays = np.empty((self.height, self.width, 3))
        rays[..., 0] = u[None, :]
        rays[..., 1] = v[:, None]
        rays[..., 2] = 1.0
        return rays

    def deproject(self, depth: np.ndarray) -> np.ndarray:
        """Points (height, width, 3) [m] in the optical frame of a depth image [m]."""
        return self.ray_directions() * np.asarray(depth, dtype=float)[..., None]

    def project(self, points_in_camera: np.ndarray) -> np.ndarray:
        """Pixel coordinates (..., 2) as (column u, row v) [px] of points (..., 3) [m]."""
        p = np.asarray(points_in_camera, dtype=float)
        return np.stack(
            [self.fx * p[..., 0] / p[..., 2] + self.cx, self.fy * p[..., 1] / p[..., 2] + self.cy],
            axis=-1,
        )
