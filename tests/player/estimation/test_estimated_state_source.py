"""The estimator as the player's state source: it starts at the start pose, stays put on a
standing robot, takes its tilt from the feet on a level plate, and a manway fix moves the
whole estimate rigidly (and learns the heading's drift rate)."""

import math

import numpy as np
import pinocchio as pin
import pytest

from models.robot_model import RobotModel
from player.estimation import EstimatedStateSource, StartPose, rigid_fit_2d
from player.exceptions import EstimatorError
from player.messages import ImuReading, Measurement

PLATE = 0.2  # [m]
DT = 0.001  # [s]


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def _measurement(robot, q, time, quaternion=None, gyro=(0.0, 0.0, 0.0)):
    """What a standing robot at q measures (no noise), the IMU reading ``quaternion``."""
    act_q = [robot.joint_q_index(n) for n in robot.actuated_joint_names]
    rotation = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    return Measurement(
        time=time,
        joint_position=q[act_q].copy(),
        joint_velocity=np.zeros(len(act_q)),
        joint_torque=np.zeros(len(act_q)),
        imu=ImuReading(
            np.array(q[3:7] if quaternion is None else quaternion, dtype=float),
            np.array(gyro, dtype=float),
            rotation.T @ np.array([0.0, 0.0, 9.81]),
        ),
        foot_force=np.full(4, 60.0),
    )


def _yaw(q):
    x, y, z, w = q[3:7]
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def test_it_starts_at_the_start_pose_and_stays_on_a_standing_robot(robot):
    q = robot.standing_configuration(x=0.3, y=-0.2, yaw=0.7, ground_height=PLATE)
    # a 6-axis IMU's heading is arbitrary: it says 0.2 rad where the robot faces 0.7
    imu = pin.Quaternion(pin.rpy.rpyToMatrix(0.0, 0.0, 0.2)).coeffs()
    source = EstimatedStateSource(robot, StartPose(0.3, -0.2, 0.7, PLATE))
    state = source.reset(_measurement(robot, q, 0.0, imu))
    np.testing.assert_allclose(state.q[:3], q[:3], atol=1e-6)  # the height from the legs
    assert _yaw(state.q) == pytest.approx(0.7, abs=1e-9)
    for k in range(1, 2001):
        state = source.update(_measurement(robot, q, k * DT, imu))
    np.testing.assert_allclose(state.q[:3], q[:3], atol=1e-3)
    np.testing.assert_allclose(state.v[:3], 0.0, atol=1e-3)
    np.testing.assert_allclose(state.q[7:], q[7:] * (np.arange(7, robot.nq) != 23), atol=1e-12)


def test_the_tilt_comes_from_the_feet_not_from_a_tilted_imu(robot):
    q = robot.standing_configuration(ground_height=PLATE)
    wrong = pin.Quaternion(pin.rpy.rpyToMatrix(math.radians(1.5), math.radians(-1.0), 0.0))
    source = EstimatedStateSource(robot, StartPose(0.0, 0.0, 0.0, PLATE))
    source.reset(_measurement(robot, q, 0.0, wrong.coeffs()))
    for k in range(1, 501):
        state = source.update(_measurement(robot, q, k * DT, wrong.coeffs()))
    roll, pitch, _ = pin.rpy.matrixToRpy(
        pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()
    )
    assert abs(roll) < math.radians(0.05) and abs(pitch) < math.radians(0.05)


def test_a_fix_moves_the_estimate_rigidly_and_learns_the_heading_drift(robot):
    q = robot.standing_configuration(x=0.1, ground_height=PLATE)
    source = EstimatedStateSource(robot, StartPose(0.1, 0.0, 0.0, PLATE))
    source.reset(_measurement(robot, q, 0.0))
    feet = source.filter.position_feet_in_world.copy()
    yaw, pivot, shift = 0.02, np.array([0.5, 0.0]), np.array([0.01, -0.03])
    source.correct(yaw, pivot, shift)
    state = source.restate()
    c, s = math.cos(yaw), math.sin(yaw)
    expected = np.array([[c, -s], [s, c]]) @ (q[:2] - pivot) + pivot + shift
    np.testing.assert_allclose(state.q[:2], expected, atol=1e-12)
    moved = (feet[:, :2] - pivot) @ np.array([[c, -s], [s, c]]).T + pivot + shift
    np.testing.assert_allclose(source.filter.position_feet_in_world[:, :2], moved, atol=1e-12)
    assert _yaw(state.q) == pytest.approx(yaw, abs=1e-9)
    assert source.heading_rate == 0.0  # one fix: no rate yet
    for k in range(50, 90_001, 50):  # 90 s later, a second fix of 0.009 rad
        source.update(_measurement(robot, q, k * DT))
    source.correct(0.009, pivot, np.zeros(2))
    assert source.heading_rate == pytest.approx(0.009 / 90.0, rel=1e-6)


def test_a_repeated_reading_is_no_new_data_and_time_going_back_is_a_fault(robot):
    q = robot.standing_configuration(ground_height=PLATE)
    source = EstimatedStateSource(robot, StartPose(0.0, 0.0, 0.0, PLATE))
    source.reset(_measurement(robot, q, 1.0))
    state = source.update(_measurement(robot, q, 1.001))
    assert source.update(_measurement(robot, q, 1.001)) is state and source.repeats == 1
    with pytest.raises(EstimatorError, match="before the last one"):
        source.update(_measurement(robot, q, 0.5))


def test_rigid_fit_recovers_a_turned_and_shifted_rectangle_in_any_corner_order():
    rng = np.random.default_rng(0)
    expected = np.array([[0.35, 0.19], [-0.35, 0.19], [-0.35, -0.19], [0.35, -0.19]])
    yaw, shift = 0.03, np.array([0.02, -0.01])
    c, s = math.cos(-yaw), math.sin(-yaw)
    # measured = the inverse motion of the fit applied to the expected corners
    measured = (expected - shift) @ np.array([[c, -s], [s, c]]).T
    measured = measured[[2, 3, 0, 1]] + 1e-4 * rng.standard_normal((4, 2))
    fit_yaw, pivot, fit_shift, order = rigid_fit_2d(measured, expected)
    assert fit_yaw == pytest.approx(yaw, abs=1e-3)
    c, s = math.cos(fit_yaw), math.sin(fit_yaw)
    mapped = (measured[order] - pivot) @ np.array([[c, -s], [s, c]]).T + pivot + fit_shift
    np.testing.assert_allclose(mapped, expected, atol=5e-4)
    with pytest.raises(EstimatorError, match="do not pair"):
        rigid_fit_2d(measured + 0.5, expected)


def test_the_gyro_bias_is_learnt_from_the_standing_feet(robot):
    """A gyro reading 0.1 deg/s per axis on a still robot: the feet say the base does not
    turn, so within a minute (time constant 20 s) the bias is known to 5 %."""
    q = robot.standing_configuration(ground_height=PLATE)
    bias = np.full(3, math.radians(0.1))
    source = EstimatedStateSource(robot, StartPose(0.0, 0.0, 0.0, PLATE))
    source.reset(_measurement(robot, q, 0.0, gyro=bias))
    for k in range(1, 60_001, 10):
        state = source.update(_measurement(robot, q, k * DT, gyro=bias))
    np.testing.assert_allclose(source.gyro_bias, bias, rtol=0.05)
    np.testing.assert_allclose(state.v[3:6], 0.0, atol=0.05 * bias[0])
