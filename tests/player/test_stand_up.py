"""``StandUp``: from the measured posture, no jump at the start, gains ramped, done or
failed by the measured joints (the physics case is in tests/player/backends/
test_a1_backend.py: standing up through the emulator)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from models import RobotModel
from models.blend import min_jerk, min_jerk_rate
from player.backends import MockBackend
from player.backends.base import DAMPING
from player.behaviours import HOLD_GAINS, StandUp, StandUpConfig
from player.runner import Runner

DT = 0.001


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def lying(robot) -> np.ndarray:
    q = robot.standing_configuration()
    for leg in ("FL", "FR", "RL", "RR"):
        q[robot.joint_q_index(f"{leg}_thigh_joint")] = 1.25
        q[robot.joint_q_index(f"{leg}_calf_joint")] = -2.6
    return q


def follows(state, command, dt):
    """Joints that go where commanded (a perfect position loop)."""
    q = state.q.copy()
    q[7:][: command.q.size] = command.q  # the actuated joints lead the joint vector
    return replace(state, q=q)


def test_min_jerk_goes_0_to_1_with_zero_rate_at_both_ends():
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == pytest.approx(1.0)
    assert min_jerk(-1.0) == 0.0 and min_jerk(2.0) == pytest.approx(1.0)
    assert min_jerk_rate(0.0) == 0.0 and min_jerk_rate(1.0) == 0.0
    s = np.linspace(0.0, 1.0, 1001)
    numeric = np.gradient([min_jerk(x) for x in s], s)
    np.testing.assert_allclose(numeric[1:-1], [min_jerk_rate(x) for x in s[1:-1]], atol=1e-4)


def test_the_first_command_holds_the_measured_posture_with_damping_only(robot):
    q0 = lying(robot)
    backend = MockBackend(robot, q0, dt=DT, dynamics=follows)
    runner = Runner(backend, robot)
    runner.reset()
    config = StandUpConfig(duration=1.0, gain_ramp=0.5)
    result = runner.run(StandUp(robot, config=config))
    assert result.ok, result.reason
    first = backend.commands[0]
    act = [robot.joint_q_index(n) for n in robot.actuated_joint_names]
    np.testing.assert_allclose(first.q, q0[act])  # the target starts where the robot is
    assert np.all(first.kp == 0.0) and np.all(first.dq == 0.0) and np.all(first.tau == 0.0)
    np.testing.assert_allclose(first.kd, DAMPING)
    kp = np.array([c.kp for c in backend.commands])
    assert np.all(np.diff(kp, axis=0) >= -1e-12)  # the gains only rise...
    full_kp, full_kd = HOLD_GAINS.vectors(robot)
    np.testing.assert_allclose(backend.commands[-1].kp, full_kp)  # ...to the hold's
    np.testing.assert_allclose(backend.commands[-1].kd, full_kd)
    targets = np.array([c.q for c in backend.commands])
    step = np.abs(np.diff(targets, axis=0)).max(axis=0)
    travel = np.abs(robot.standing_configuration()[act] - q0[act])
    # the largest step of the target: the min-jerk peak rate 1.875 travel / T, times dt
    np.testing.assert_array_less(step, 1.875 * travel / config.duration * DT + 1e-9)
    assert result.ticks == pytest.approx(config.duration / DT, abs=2)
    assert "standing" in result.reason


def test_joints_that_do_not_follow_fail_the_stand_naming_the_worst(robot):
    q0 = lying(robot)
    backend = MockBackend(robot, q0, dt=DT)  # nothing moves
    runner = Runner(backend, robot)
    runner.reset()
    config = StandUpConfig(duration=0.5, gain_ramp=0.2, settle=0.2)
    result = runner.run(StandUp(robot, config=config))
    assert not result.ok
    assert "not standing 0.2 s after the stand" in result.reason
    assert "calf_joint is 0.800 from the stance" in result.reason
    assert result.ticks == pytest.approx((config.duration + config.settle) / DT, abs=2)


@pytest.mark.parametrize(
    "field, value", [("duration", 0.0), ("gain_ramp", -1.0), ("tolerance", math.nan)]
)
def test_a_bad_config_is_refused_by_name(field, value):
    with pytest.raises(ValueError, match=f"StandUpConfig.{field} must be > 0"):
        StandUpConfig(**{field: value})
