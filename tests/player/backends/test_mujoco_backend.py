"""The MuJoCo backend: motor commands applied as the A1's drivers do, measurements of what a
robot senses, bad data refused by name."""

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel, default_column
from models.rotations import rotation_from_xyzw
from player.backends import MujocoBackend, check_state
from player.behaviours import Hold
from player.exceptions import BackendError, SensorError
from player.messages import MotorCommand


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


@pytest.fixture(scope="module")
def backend(robot):
    with MujocoBackend(default_column(), robot) as backend:
        yield backend


def test_check_state_names_the_first_bad_value():
    q, v = np.zeros(24), np.zeros(23)
    check_state(q, v)
    q[9] = np.nan
    with pytest.raises(SensorError, match=r"q\[9\] is nan"):
        check_state(q, v)
    q[9] = 0.0
    v[4] = -np.inf
    with pytest.raises(SensorError, match=r"v\[4\] is -inf"):
        check_state(q, v)


def test_refuses_bad_commands_and_damps(robot):
    n = len(robot.actuated_joint_names)
    with MujocoBackend(default_column(), robot) as backend:
        with pytest.raises(BackendError, match="before reset"):
            backend.step(MotorCommand.zeros(n))
        backend.reset()
        bad = MotorCommand.zeros(n)
        bad.kd[3] = np.nan
        with pytest.raises(BackendError, match=r"kd\[3\] is nan: 16 finite values"):
            backend.step(bad)
        with pytest.raises(BackendError, match=r"q must have 16 entries, got shape \(3,\)"):
            backend.step(MotorCommand.torque(np.zeros(3)))
        measurement = backend.damp()
        assert np.all(np.isfinite(measurement.true_state.q))
        applied = backend.data.ctrl[backend.actuator_ids]
        assert np.all(np.abs(applied) <= robot.tau_max)


def test_the_drivers_apply_the_pd_law_and_clip(backend, robot):
    measurement = backend.reset()
    n = len(robot.actuated_joint_names)
    command = MotorCommand.zeros(n)
    rng = np.random.default_rng(3)
    command.q[:] = measurement.joint_position + rng.normal(scale=0.01, size=n)
    command.dq[:] = rng.normal(scale=0.1, size=n)
    command.kp[:], command.kd[:] = 20.0, 0.5
    command.tau[:] = rng.normal(scale=1.0, size=n)
    command.tau[0] = 1e3  # far beyond the limit: clipped
    expected = (
        command.tau
        + command.kp * (command.q - measurement.joint_position)
        + command.kd * (command.dq - measurement.joint_velocity)
    )
    after = backend.step(command)
    applied = backend.data.ctrl[backend.actuator_ids]
    np.testing.assert_allclose(applied, np.clip(expected, -robot.tau_max, robot.tau_max))
    assert applied[0] == robot.tau_max[0]
    np.testing.assert_allclose(after.joint_torque, applied, atol=1e-9)


def test_measurements_are_what_the_sensors_read(backend, robot):
    measurement = backend.reset()
    hold = Hold(robot)
    hold.start(measurement.true_state, backend.dt)
    for _ in range(500):  # stand still on the plate
        measurement = backend.step(hold.tick(measurement.true_state))
    truth = measurement.true_state
    act_q = [robot.joint_q_index(n) for n in robot.actuated_joint_names]
    np.testing.assert_allclose(measurement.joint_position, truth.q[act_q])
    np.testing.assert_allclose(measurement.joint_velocity, truth.v[robot.actuated_v_indices])
    imu = measurement.imu
    np.testing.assert_allclose(
        rotation_from_xyzw(imu.orientation),
        pin.Quaternion(truth.q[3:7]).toRotationMatrix(),
        atol=1e-9,
    )
    np.testing.assert_allclose(imu.angular_velocity, truth.v[3:6], atol=1e-9)
    # Nearly at rest: the accelerometer reads gravity's reaction in the base frame.
    gravity_in_base = pin.Quaternion(truth.q[3:7]).toRotationMatrix().T @ [0.0, 0.0, 9.81]
    np.testing.assert_allclose(imu.linear_acceleration, gravity_in_base, atol=0.2)
    # The plate carries the robot's weight through the four feet.
    weight = pin.computeTotalMass(robot.model) * 9.81  # [N]
    assert np.all(measurement.foot_force > 0.1 * weight / 4)
    assert abs(measurement.foot_force.sum() - weight) < 0.1 * weight


def test_rotation_from_quaternion_matches_pinocchio():
    rng = np.random.default_rng(0)
    for _ in range(50):
        quat = rng.normal(size=4)
        expected = pin.Quaternion(quat / np.linalg.norm(quat)).toRotationMatrix()
        assert np.allclose(rotation_from_xyzw(quat), expected, atol=1e-14)
