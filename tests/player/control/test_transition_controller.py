"""The transition mode: PD plus feed-forward, gravity models, clipping, and a stand in MuJoCo."""

import numpy as np
import pinocchio as pin
import pytest

from models.column import default_column
from player.backends import MujocoBackend
from player.behaviours import static_gravity_torques
from player.control.joint_gains import JointGains
from player.control.transition_controller import FeedForward, TransitionController
from player.messages import RobotState
from tests.player.control.conftest import random_standing_state


def test_gravity_models(robot):
    rng = np.random.default_rng(11)
    q, _ = random_standing_state(robot, rng)
    free = TransitionController(robot, feed_forward=FeedForward.GRAVITY)
    gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    np.testing.assert_allclose(free.gravity_torques(q), gravity[robot.actuated_v_indices])
    stance = TransitionController(robot, feed_forward=FeedForward.STANCE_GRAVITY)
    np.testing.assert_allclose(
        stance.gravity_torques(q), static_gravity_torques(robot, q), atol=1e-9
    )
    three = np.array([True, False, True, True])
    feet = tuple(f for f, s in zip(robot.foot_frames, three, strict=True) if s)
    np.testing.assert_allclose(
        stance.gravity_torques(q, three), static_gravity_torques(robot, q, feet), atol=1e-9
    )


def test_pd_law_with_given_feed_forward_and_clipping(robot):
    rng = np.random.default_rng(12)
    q, v = random_standing_state(robot, rng)
    gains = JointGains(kp=10.0, kd=0.5, kp_linear=300.0, kd_linear=7.0)
    controller = TransitionController(robot, gains)
    q_d, v_d = q.copy(), rng.normal(0.0, 0.1, robot.nv)
    q_d[7:] += rng.normal(0.0, 0.05, robot.nq - 7)
    tau_ff = rng.normal(0.0, 1.0, robot.tau_max.size)
    state = RobotState(0.0, q, v)
    controller.compute(state, q_d, v_d, tau_ff=tau_ff)
    tau = controller.tau.copy()
    act_q = [robot.joint_q_index(n) for n in robot.actuated_joint_names]
    act_v = robot.actuated_v_indices
    kp = np.array([300.0 if n == "arm_extend_joint" else 10.0 for n in robot.actuated_joint_names])
    kd = np.array([7.0 if n == "arm_extend_joint" else 0.5 for n in robot.actuated_joint_names])
    np.testing.assert_allclose(
        tau, tau_ff + kp * (q_d[act_q] - q[act_q]) + kd * (v_d[act_v] - v[act_v])
    )
    command = controller.compute(state, q_d, v_d, tau_ff=np.full(robot.tau_max.size, 1e4))
    np.testing.assert_allclose(command.tau, 1e4)  # the drivers clip, not the controller
    assert controller.torque_ratio == pytest.approx(np.max(controller.tau / robot.tau_max))
    assert controller.torque_ratio > 100.0


def test_holds_the_stand_in_mujoco(robot):
    backend = MujocoBackend(default_column(), robot)
    state = backend.reset().true_state
    q_d, v_d = state.q.copy(), np.zeros(robot.nv)
    controller = TransitionController(robot)
    for _ in range(1000):
        state = backend.step(controller.compute(state, q_d, v_d)).true_state
    assert np.linalg.norm(state.q[:3] - q_d[:3]) < 0.01
    assert np.abs(state.q[7:] - q_d[7:])[:12].max() < 0.05
