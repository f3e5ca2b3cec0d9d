"""Leg geometry from the robot model (against its URDF and edits of it); reach and clamp."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from models import robot_description as rd
from player.gait import GaitError, LegGeometry, LegReach
from tests.player.gait.robot_edits import stretched_robot


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def test_from_robot_model_reads_the_urdf_numbers(robot: RobotModel) -> None:
    """Against the URDF text pinocchio was built from, parsed independently."""
    root = ET.fromstring(rd.robot_urdf())

    def joint(name: str) -> ET.Element:
        element = root.find(f"./joint[@name='{name}']")
        assert element is not None, name
        return element

    def xyz(name: str) -> np.ndarray:
        return np.array([float(v) for v in joint(name).find("origin").get("xyz").split()])

    def limits(name: str) -> tuple[float, float]:
        limit = joint(name).find("limit")
        return float(limit.get("lower")), float(limit.get("upper"))

    knee_lower, knee_upper = limits("FL_calf_joint")
    sphere = root.find("./link[@name='FL_foot']/collision/geometry/sphere")
    expected = LegGeometry(
        hip_in_base=tuple(tuple(xyz(f"{leg}_hip_joint")[:2]) for leg in rd.LEG_NAMES),
        hip_offset=tuple(xyz(f"{leg}_thigh_joint")[1] for leg in rd.LEG_NAMES),
        thigh_length=float(np.linalg.norm(xyz("FL_calf_joint"))),
        calf_length=float(np.linalg.norm(xyz("FL_foot_fixed"))),
        knee_min=abs(knee_upper),
        knee_max=abs(knee_lower),
        foot_radius=float(sphere.get("radius")),
        hip_roll_limit=limits("FL_hip_joint")[1],
    )
    assert LegGeometry.from_robot_model(robot) == expected
    assert expected.foot_radius == rd.FOOT_RADIUS


def test_geometry_follows_the_model(robot: RobotModel) -> None:
    """Edit the pinocchio model: every number of the geometry follows it."""
    original = LegGeometry.from_robot_model(robot)
    stretched = LegGeometry.from_robot_model(stretched_robot())
    for i in range(4):
        np.testing.assert_allclose(
            stretched.hip_in_base[i], np.array(original.hip_in_base[i]) * [1.1, 1.2]
        )
    assert stretched.hip_offset == original.hip_offset
    assert (stretched.thigh_length, stretched.calf_length) == pytest.approx((0.25, 0.3))
    assert (stretched.knee_min, stretched.knee_max) == (0.5, 2.5)
    assert stretched.hip_roll_limit == 0.6
    assert stretched.foot_radius == 0.03
    assert LegReach.from_robot_model(stretched_robot()).geometry == stretched


def test_legs_that_differ_are_rejected() -> None:
    lopsided = RobotModel()
    model = lopsided.model
    calf_id = model.getJointId("RR_calf_joint")
    model.jointPlacements[calf_id] = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.21]))
    with pytest.raises(GaitError, match="thigh_length"):
        LegGeometry.from_robot_model(lopsided)


@pytest.mark.parametrize("stretched", [False, True])
def test_leg_span_formula_matches_forward_kinematics(robot: RobotModel, stretched: bool) -> None:
    """|foot - hip|^2 - o^2 = l1^2 + l2^2 + 2 l1 l2 cos(knee) for random joint angles, on
    the A1 and on an edited model (the geometry is the model's, not the A1's)."""
    robot = stretched_robot() if stretched else robot
    model, data = robot.model, robot.model.createData()
    geometry = LegGeometry.from_robot_model(robot)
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
    reach = LegReach.from_robot_model(robot)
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
    reach = LegReach.from_robot_model(robot)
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
            assert abs(roll) == pytest.approx(reach.roll_ratio * reach.geometry.hip_roll_limit)
