"""PlayTrajectory: PD on the library trajectory plus its optimised torque."""

import numpy as np
import pytest

import library
from models import RobotModel, default_column
from player.behaviours import TRANSITION_GAINS, PlaybackConfig, PlayTrajectory, Status
from player.control import JointGains
from player.control.stance_retarget import RetargetConfig
from player.messages import RobotState
from player.trials import offset_configuration


def test_on_the_trajectory_the_command_is_the_optimised_torque():
    """On the plan the command is its torque. (The plan's feet pivot where a ball rolls:
    with the retargeting's rolling on, a robot exactly on the plan has its stance legs
    reach for where the balls would have rolled, and the swing legs answer any lag of the
    base: both are off here.)"""
    robot = RobotModel()
    config = PlaybackConfig(retarget=RetargetConfig(rolling=False, swing=False))
    play = PlayTrajectory(robot, default_column(), library.load("down"), 0, config)
    dt = 0.001
    play.start(RobotState(0.0, *play.initial_state()), dt)
    trajectory = play.trajectory
    sampler = library.TrajectorySampler(trajectory)  # an independent one
    q_d, v_d, tau_ff = sampler.buffers()
    ticks = int(round(play.duration / dt))
    for tick in range(ticks):
        sampler.sample(trajectory.start_time + tick * dt, q_d, v_d, tau_ff)
        state = RobotState(tick * dt, q_d.copy(), v_d.copy())  # on the plan
        command = play.tick(state)
        assert command is not None
        # no PD correction: on the plan the stance legs' retargeting is the closed-form IK's
        # round trip, exact to ~1e-8 rad (1e-5 N m at the transition gains)
        np.testing.assert_allclose(command.tau, tau_ff, atol=1e-5)
        np.testing.assert_allclose(play.controller.tau, tau_ff, atol=1e-5)
    assert play.max_joint_error < 1e-7
    last = min(trajectory.start_time + ticks * dt, trajectory.end_time)
    sampler.sample(last, q_d, v_d, tau_ff)
    state = RobotState(ticks * dt, q_d.copy(), v_d.copy())
    np.testing.assert_allclose(play.tick(state).tau, tau_ff, atol=1e-5)
    held = 0
    while play.tick(state) is not None:  # the last knot held, then done
        held += 1
    assert abs(held * dt - play.config.settle) <= 2 * dt
    assert play.status is Status.DONE


def test_a_joint_error_is_corrected_with_the_transition_gains():
    robot = RobotModel()
    config = PlaybackConfig(retarget=None)  # the joint PD alone
    play = PlayTrajectory(robot, default_column(), library.load("down"), 0, config)
    q, v = play.initial_state()
    index = robot.joint_q_index("FL_calf_joint")
    q[index] -= 0.01  # [rad] the calf lags its reference
    play.start(RobotState(0.0, q, v), 0.001)
    play.tick(RobotState(0.0, q, v))
    tau = play.controller.tau
    act = list(robot.actuated_joint_names).index("FL_calf_joint")
    assert tau[act] - play.trajectory.tau[0][act] == pytest.approx(TRANSITION_GAINS.kp * 0.01)
    kp, _ = JointGains(kp=1.0, kp_arm=2.0, kp_linear=3.0).vectors(robot)
    names = robot.actuated_joint_names
    assert kp[names.index("FL_hip_joint")] == 1.0
    assert kp[names.index("arm_pitch_joint")] == 2.0
    assert kp[names.index("arm_extend_joint")] == 3.0


@pytest.mark.parametrize(
    "offset, height, refused",
    [
        ((0.02, -0.02, 5.0), 0.0, False),  # a corner the start-offset test proves
        ((-0.02, 0.02, -5.0), 0.0, False),
        ((0.025, 0.0, 0.0), 0.0, True),  # forward beyond the box
        ((0.0, -0.025, 0.0), 0.0, True),  # sideways
        ((0.0, 0.0, 6.0), 0.0, True),  # turned
        ((0.0, 0.0, 0.0), 0.05, True),  # not on the plate the plan starts on
    ],
)
def test_a_start_beyond_the_tolerance_is_refused(offset, height, refused):
    robot = RobotModel()
    play = PlayTrajectory(robot, default_column(), library.load("down"), 0)
    q, v = play.initial_state()
    forward, left, yaw = offset
    q = offset_configuration(q, (forward, left, np.deg2rad(yaw)))
    q[2] += height
    assert play.start_offset(q) == pytest.approx((forward, left, np.deg2rad(yaw), height))
    play.start(RobotState(0.0, q, v), 0.001)
    if refused:
        assert play.status is Status.FAILED
        assert "beyond the start tolerance" in play.reason
        assert "re-approach" in play.reason
        assert play.tick(RobotState(0.0, q, v)) is None
    else:
        assert play.status is Status.RUNNING
        assert play.trajectory.frame == "world:tray0:anchored"
        assert play.tick(RobotState(0.0, q, v)) is not None
