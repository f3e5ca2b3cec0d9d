"""PlayTrajectory: PD on the library trajectory plus its optimised torque."""

import numpy as np
import pytest

import library
from models import RobotModel, default_column
from player.behaviours import TRANSITION_GAINS, PlayTrajectory, Status
from player.control import JointGains
from player.messages import RobotState


def test_on_the_trajectory_the_command_is_the_optimised_torque():
    robot = RobotModel()
    play = PlayTrajectory(robot, default_column(), library.load("down"), 0)
    dt = 0.001
    play.start(RobotState(0.0, *play.initial_state()), dt)
    trajectory = play.trajectory
    sampler = library.TrajectorySampler(trajectory)  # an independent one
    q_d, v_d, tau_ff = sampler.buffers()
    for tick in range(int(round(play.duration / dt))):
        sampler.sample(trajectory.start_time + tick * dt, q_d, v_d, tau_ff)
        state = RobotState(tick * dt, q_d.copy(), v_d.copy())  # on the plan
        command = play.tick(state)
        assert command is not None
        np.testing.assert_allclose(command.tau, tau_ff, atol=1e-9)
        np.testing.assert_allclose(play.controller.tau, tau_ff, atol=1e-9)  # no PD correction
    assert play.max_joint_error < 1e-12
    np.testing.assert_allclose(play.tick(state).tau, trajectory.tau[-1], atol=1e-9)
    held = 0
    while play.tick(state) is not None:  # the last knot held, then done
        held += 1
    assert abs(held * dt - play.config.settle) <= 2 * dt
    assert play.status is Status.DONE


def test_a_joint_error_is_corrected_with_the_transition_gains():
    robot = RobotModel()
    play = PlayTrajectory(robot, default_column(), library.load("down"), 0)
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
