"""Closed-form leg kinematics against pinocchio: positions, round trips, Jacobians, Jdot qdot."""

import numpy as np
import pinocchio as pin
import pytest

from models import robot_description as rd
from player.control.exceptions import ControlError, UnreachableFootError
from player.control.leg_kinematics import LegKinematics

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def legs(robot):
    return [LegKinematics.from_robot_model(robot, leg) for leg in rd.LEG_NAMES]


def leg_indices(robot, leg):
    names = [f"{leg}_{part}_joint" for part in ("hip", "thigh", "calf")]
    return [robot.joint_q_index(n) for n in names], [robot.joint_v_index(n) for n in names]


def random_posture(robot, rng):
    """q with the base at the origin, unrotated, and every joint inside its limits."""
    model = robot.model
    q = pin.neutral(model)
    q[7:] = rng.uniform(model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
    return q


def foot_in_base(robot, q, leg):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(f"{leg}_foot")].translation.copy()


def below_hip(leg, angles):
    """Whether the foot lies below the hip in the abducted frame (the branch inverse picks)."""
    s1, c1, _, _, foot = leg.points(*angles)
    return -s1 * (foot[1] - leg.hip[1]) + c1 * (foot[2] - leg.hip[2]) < 0.0


def test_geometry_is_read_from_the_model(robot, legs):
    model = robot.model
    for leg in legs:
        thigh = model.jointPlacements[model.getJointId(f"{leg.name}_thigh_joint")].translation
        np.testing.assert_array_equal(leg.thigh, thigh)
        assert leg.knee_side == -1.0  # the A1's knees bend backwards (negative angles)


def test_forward_matches_pinocchio(robot, legs):
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = random_posture(robot, rng)
        for leg in legs:
            q_index, _ = leg_indices(robot, leg.name)
            np.testing.assert_allclose(
                leg.forward(*q[q_index]), foot_in_base(robot, q, leg.name), atol=1e-12
            )


def test_inverse_round_trip_at_random_reachable_points(robot, legs):
    """Targets from random postures in the joint limits with the foot below the hip (the
    branch the closed form picks): FK(IK(p)) = p to 1e-9 m and the angles come back."""
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(200):
        q = random_posture(robot, rng)
        for leg in legs:
            q_index, _ = leg_indices(robot, leg.name)
            if not below_hip(leg, q[q_index]):
                continue
            target = foot_in_base(robot, q, leg.name)
            angles = leg.inverse(*target)
            reached = q.copy()
            reached[q_index] = angles
            np.testing.assert_allclose(foot_in_base(robot, reached, leg.name), target, atol=1e-9)
            np.testing.assert_allclose(angles, q[q_index], atol=1e-9)
            checked += 1
    assert checked > 200


def test_jacobian_matches_pinocchio_and_finite_differences(robot, legs):
    rng = np.random.default_rng(2)
    model, data = robot.model, robot.model.createData()
    for _ in range(20):
        q = random_posture(robot, rng)
        pin.computeJointJacobians(model, data, q)
        for leg in legs:
            q_index, v_index = leg_indices(robot, leg.name)
            jacobian = np.array(leg.jacobian(leg.points(*q[q_index]))).T
            frame = robot.frame_id(f"{leg.name}_foot")
            expected = pin.getFrameJacobian(model, data, frame, _LWA)[:3, v_index]
            np.testing.assert_allclose(jacobian, expected, atol=1e-12)
            step = 1e-6
            for k in range(3):
                plus, minus = list(q[q_index]), list(q[q_index])
                plus[k] += step
                minus[k] -= step
                column = (np.array(leg.forward(*plus)) - leg.forward(*minus)) / (2 * step)
                np.testing.assert_allclose(jacobian[:, k], column, atol=1e-8)


def test_bias_acceleration_matches_pinocchio(robot, legs):
    rng = np.random.default_rng(3)
    model, data = robot.model, robot.model.createData()
    for _ in range(20):
        q = random_posture(robot, rng)
        v = np.zeros(model.nv)
        v[6:] = rng.normal(0.0, 3.0, model.nv - 6)
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        for leg in legs:
            q_index, v_index = leg_indices(robot, leg.name)
            frame = robot.frame_id(f"{leg.name}_foot")
            expected = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear
            got = leg.bias_acceleration(leg.points(*q[q_index]), tuple(v[v_index]))
            np.testing.assert_allclose(got, expected, atol=1e-10)


@pytest.mark.parametrize(
    ("offset", "match"),
    [
        ((0.0, 0.0, -0.45), "from the thigh joint, outside the knee's"),  # too far below
        ((0.0, 0.0, -0.01), "inside its"),  # within the hip's lateral offset of its axis
    ],
)
def test_an_unreachable_target_raises_a_clear_error(legs, offset, match):
    leg = legs[0]
    target = tuple(h + d for h, d in zip(leg.hip, offset, strict=True))
    with pytest.raises(UnreachableFootError, match=match) as caught:
        leg.inverse(*target)
    assert isinstance(caught.value, ControlError)
    assert caught.value.leg == "FL"
    assert "leg FL" in str(caught.value)


def test_a_saturated_knee_keeps_the_foot_pointed_at_the_target(legs):
    """0.37 m straight below the thigh joint needs a straighter knee than its range allows:
    the knee stops at its limit and the thigh aims the foot at the target."""
    leg = legs[0]
    thigh = np.array(leg.hip) + leg.thigh
    target = thigh + [0.0, 0.0, -0.37]
    q1, q2, q3 = leg.inverse(*target)
    assert q3 == leg.upper[2]  # the straightest knee
    assert all(lo <= q <= hi for q, lo, hi in zip((q1, q2, q3), leg.lower, leg.upper, strict=True))
    _, _, thigh_joint, _, foot = leg.points(q1, q2, q3)
    towards = (np.array(foot) - thigh_joint) / np.linalg.norm(np.array(foot) - thigh_joint)
    np.testing.assert_allclose(towards, [0.0, 0.0, -1.0], atol=1e-12)
