"""Rotations of pinocchio's base quaternion (x, y, z, w), without loading pinocchio or MuJoCo:
small enough for a control tick, and importable by every layer."""

from __future__ import annotations

import math

import numpy as np


def rotation_from_xyzw(quat: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of a quaternion in pinocchio's (x, y, z, w) order, of any norm."""
    x, y, z, w = (float(c) for c in quat)
    scale = 2.0 / (x * x + y * y + z * z + w * w)  # also normalises the quaternion
    xx, yy, zz = scale * x * x, scale * y * y, scale * z * z
    xy, xz, yz = scale * x * y, scale * x * z, scale * y * z
    wx, wy, wz = scale * w * x, scale * w * y, scale * w * z
    return np.array(
        [
            [1.0 - yy - zz, xy - wz, xz + wy],
            [xy + wz, 1.0 - xx - zz, yz - wx],
            [xz - wy, yz + wx, 1.0 - xx - yy],
        ]
    )


def yaw_from_xyzw(quat: np.ndarray) -> float:
    """[rad] heading about world z of the frame a quaternion (x, y, z, w) turns to: the angle
    of its x axis in the world's x-y plane."""
    x, y, z, w = (float(c) for c in quat)
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)
