"""Re-anchoring a plan onto the measured start (player/control/start_anchor.py)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import library
from models import RobotModel, default_column
from models.rotations import yaw_from_xyzw
from player.control.start_anchor import AnchorLimits, anchor_transform, start_offset
from player.trials import offset_configuration

DEG = math.pi / 180.0
FREE = AnchorLimits(forward=(-1.0, 1.0), left=(-1.0, 1.0), yaw=(-math.pi, math.pi))


def knot(x: float, y: float, yaw: float) -> np.ndarray:
    q = RobotModel().standing_configuration()
    q[:2] = x, y
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
    return q


def moved(T: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float]:
    """The base's x-y and yaw of ``q`` moved by the planar transform ``T``."""
    xy = T[:2, :2] @ q[:2] + T[:2, 3]
    return xy, yaw_from_xyzw(q[3:7]) + math.atan2(T[1, 0], T[0, 0])


@pytest.mark.parametrize("heading", [0.0, 1.2, -2.8])
def test_the_offset_is_read_in_the_frame_of_the_planned_heading(heading):
    first = knot(0.3, -0.2, heading)
    q = offset_configuration(first, (0.015, -0.01, 3 * DEG))
    forward, left, yaw = start_offset(q, first)
    assert (forward, left, yaw) == pytest.approx((0.015, -0.01, 3 * DEG), abs=1e-12)


@pytest.mark.parametrize("heading", [0.0, 2.0])
def test_free_limits_move_the_first_knot_onto_the_measured_base(heading):
    first = knot(0.1, 0.2, heading)
    q = offset_configuration(first, (-0.02, 0.03, -4 * DEG))
    xy, yaw = moved(anchor_transform(q, first, FREE), first)
    assert xy == pytest.approx(q[:2], abs=1e-12)
    assert yaw == pytest.approx(yaw_from_xyzw(q[3:7]), abs=1e-12)


def test_the_default_limits_move_forward_and_sideways_but_never_back_nor_turned():
    first = knot(0.0, 0.0, 0.5)
    ahead = offset_configuration(first, (0.015, -0.01, 4 * DEG))
    xy, yaw = moved(anchor_transform(ahead, first, AnchorLimits()), first)
    assert start_offset(np.r_[xy, ahead[2:]], first)[:2] == pytest.approx((0.015, -0.01))
    assert yaw == pytest.approx(0.5)  # the turn is left to the retargeting
    behind = offset_configuration(first, (-0.015, 0.03, 0.0))
    xy, _ = moved(anchor_transform(behind, first, AnchorLimits()), first)
    # nothing backward; sideways clipped to the limit
    assert start_offset(np.r_[xy, behind[2:]], first)[:2] == pytest.approx((0.0, 0.02))


def test_limits_that_exclude_zero_are_refused():
    with pytest.raises(ValueError, match="AnchorLimits.forward must contain 0"):
        AnchorLimits(forward=(0.01, 0.02))


def test_an_anchored_trajectory_moves_rigidly_and_names_its_frame():
    column = default_column()
    trajectory = library.load("down", column=column)
    plain = library.trajectory_in_world(trajectory, column, 0)
    T = np.eye(4)
    T[:2, :2] = ((math.cos(0.1), -math.sin(0.1)), (math.sin(0.1), math.cos(0.1)))
    T[:2, 3] = 0.02, -0.01
    anchored = library.trajectory_in_world(trajectory, column, 0, anchor=T)
    assert anchored.frame == "world:tray0:anchored"
    assert anchored.q[:, :3] == pytest.approx(plain.q[:, :3] @ T[:3, :3].T + T[:3, 3])
    assert np.array_equal(anchored.q[:, 7:], plain.q[:, 7:])
    yaws = [
        yaw_from_xyzw(a[3:7]) - yaw_from_xyzw(b[3:7])
        for a, b in zip(anchored.q, plain.q, strict=True)
    ]
    assert np.allclose(np.angle(np.exp(1j * np.array(yaws))), 0.1)
