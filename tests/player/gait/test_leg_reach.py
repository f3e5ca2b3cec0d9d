"""Leg geometry against the pinocchio model; the reach check and clamp."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from player.gait import LegGeometry, LegReach


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def test_defaults_are_the_urdf_numbers(robot: RobotModel) -> None:
    assert LegGeometry.from_robot_model(robot) == LegGeometry()


def test_leg_span_formula_matches_forward_kinematics(robot: RobotModel) -> None:
    """|foot - hip|^2 - o^2 = l1^2 + l2^2 + 2 l1 l2 cos(knee) for random joint angles."""
    model, data = robot.model, robot.model.createData()
    geometry = LegGeometry()
    rng = np.random.default_rng(30)
    for _ in range(50):
        q = robot.standing_configuration()
        for leg in ("FL", "FR", "RL", "RR"):
            for part in ("hip", "thigh", "calf"):
                j = model.joints[model.getJointId(f"{leg}_{part}_joint")].idx_q
                q[j] = rng.uniform(model.lowerPositionLimit[j], model.upperPositionLimit[j])
        pin.framesForwardKinematics(model, data, q)
        for i, leg in enumerate(("FL", "FR", "RL", "RR")):
            hip = data.oMi[model.getJointId(f"{leg}_hip_joint")].translation
            foot = data.oMf[model.getFrameId(f"{leg}_foot")].translation
            knee = q[model.joints[model.getJointId(f"{leg}_calf_joint")].idx_q]
            a, b = geometry.thigh_length, geometry.calf_length
            span2 = np.sum((foot - hip) ** 2) - geometry.hip_offset[i] ** 2
            assert span2 == pytest.approx(a * a + b * b + 2 * a * b * math.cos(knee), abs=1e-12)


def test_standing_feet_are_reachable_and_clamp_lands_reachable(robot: RobotModel) -> None:
    reach = LegReach()
    q = robot.standing_configuration(0.3, -0.2, 0.7, 0.0)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    rng = np.random.default_rng(31)
    for i, frame in enumerate(robot.foot_frames):
        foot = data.oMf[robot.frame_id(frame)].translation.copy()
        assert reach.is_reachable(i, foot, q[:3], 0.7)
        for _ in range(200):
            target = foot + np.append(rng.uniform(-0.5, 0.5, 2), 0.0)
            clamped, moved = reach.clamp(i, target, q[:3], 0.7)
            assert reach.is_reachable(i, clamped, q[:3], 0.7)
            assert moved != reach.is_reachable(i, target, q[:3], 0.7)
            assert clamped[2] == target[2]


def test_hip_roll_matches_forward_kinematics(robot: RobotModel) -> None:
    """The analytic roll, and the lateral band's edges, against pinocchio."""
    model, data = robot.model, robot.model.createData()
    reach = LegReach()
    rng = np.random.default_rng(32)
    for _ in range(50):
        q = robot.standing_configuration(*rng.uniform(-0.5, 0.5, 2), rng.uniform(-3, 3))
        yaw = pin.rpy.matrixToRpy(pin.Quaternion(q[3:7]).toRotationMatrix())[2]
        ranges = {"hip": (-0.8, 0.8), "thigh": (0.5, 1.2), "calf": (-2.0, -0.92)}
        for leg in ("FL", "FR", "RL", "RR"):  # feet below the hips, as when walking
            for part, (lo, hi) in ranges.items():
                q[model.joints[model.getJointId(f"{leg}_{part}_joint")].idx_q] = rng.uniform(lo, hi)
        pin.framesForwardKinematics(model, data, q)
        for i, leg in enumerate(("FL", "FR", "RL", "RR")):
            foot = data.oMf[model.getFrameId(f"{leg}_foot")].translation
            roll = q[model.joints[model.getJointId(f"{leg}_hip_joint")].idx_q]
            assert reach.hip_roll(i, foot, q[:3], yaw) == pytest.approx(roll, abs=1e-9)
    height = 0.25
    for i in range(4):
        o = reach.geometry.hip_offset[i]
        for dy in reach.lateral_band(height, i):
            roll = math.atan2(dy, height) - math.asin(o / math.hypot(dy, height))
            assert abs(roll) == pytest.approx(0.9 * reach.geometry.hip_roll_limit)
