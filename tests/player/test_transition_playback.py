"""TransitionPlayback: PD on the library trajectory plus its optimised torque."""

import numpy as np
import pytest

import library
from models import RobotModel, default_column
from player.control import JointGains
from player.messages import RobotState
from player.transition_playback import TRANSITION_GAINS, TransitionPlayback


def test_on_the_trajectory_the_command_is_the_optimised_torque():
    robot = RobotModel()
    play = TransitionPlayback(robot, default_column(), library.load("down"), 0)
    for fraction in (0.0, 0.37, 1.0):
        elapsed = fraction * play.duration
        k = int(np.argmin(np.abs(play.trajectory.t - (play.trajectory.start_time + elapsed))))
        elapsed = play.trajectory.t[k] - play.trajectory.start_time
        state = RobotState(elapsed, play.trajectory.q[k].copy(), play.trajectory.v[k].copy())
        tau = play.command(state, elapsed)
        expected = np.clip(play.trajectory.tau[k], -robot.tau_max, robot.tau_max)
        assert np.allclose(tau, expected, atol=1e-9)
    assert play.max_joint_error < 1e-12


def test_a_joint_error_is_corrected_with_the_transition_gains():
    robot = RobotModel()
    play = TransitionPlayback(robot, default_column(), library.load("down"), 0)
    q, v = play.initial_state()
    index = robot.joint_q_index("FL_calf_joint")
    q[index] -= 0.01  # [rad] the calf lags its reference
    tau = play.command(RobotState(0.0, q, v), 0.0)
    act = list(robot.actuated_joint_names).index("FL_calf_joint")
    assert tau[act] - play.trajectory.tau[0][act] == pytest.approx(TRANSITION_GAINS.kp * 0.01)
    kp, _ = JointGains(kp=1.0, kp_arm=2.0, kp_linear=3.0).vectors(robot)
    names = robot.actuated_joint_names
    assert kp[names.index("FL_hip_joint")] == 1.0
    assert kp[names.index("arm_pitch_joint")] == 2.0
    assert kp[names.index("arm_extend_joint")] == 3.0
