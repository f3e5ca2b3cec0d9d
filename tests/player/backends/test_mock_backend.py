"""The scripted backend: still by default, moved by a dynamics function, faults on cue."""

from dataclasses import replace

import numpy as np
import pytest

from models import RobotModel
from player.backends import MockBackend, TrueStateSource
from player.exceptions import BackendError, EstimatorError, SensorError
from player.messages import MotorCommand


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def test_holds_still_records_commands_and_faults_on_cue(robot):
    q = robot.standing_configuration(0.0, 0.0, 0.0)
    backend = MockBackend(robot, q, dt=0.002, faults={2: SensorError("imu: stale")})
    with pytest.raises(BackendError, match="before reset"):
        backend.step(MotorCommand.zeros(16))
    first = backend.reset()
    assert first.time == 0.0 and first.true_state is not None
    command = MotorCommand.torque(np.arange(16.0))
    second = backend.step(command)
    command.tau[:] = -1.0  # the recorded copy does not change
    backend.step(command)
    with pytest.raises(SensorError, match="imu: stale"):
        backend.step(command)
    assert second.time == pytest.approx(0.002)
    np.testing.assert_array_equal(second.true_state.q, q)
    np.testing.assert_array_equal(backend.commands[0].tau, np.arange(16.0))
    assert len(backend.commands) == 2
    backend.damp()
    assert backend.damped == 1 and np.all(backend.commands[-1].kd > 0.0)
    with backend:
        pass
    assert backend.closed


def test_dynamics_move_the_robot_and_truth_can_be_withheld(robot):
    q = robot.standing_configuration(0.0, 0.0, 0.0)

    def creep(state, command, dt):
        moved = state.q.copy()
        moved[0] += 0.1 * dt
        return replace(state, q=moved)

    backend = MockBackend(robot, q, dynamics=creep)
    backend.reset()
    for _ in range(10):
        measurement = backend.step(MotorCommand.zeros(16))
    assert measurement.true_state.q[0] == pytest.approx(0.001)
    blind = MockBackend(robot, q, truth=False)
    with pytest.raises(EstimatorError, match="no true state"):
        TrueStateSource().reset(blind.reset())
