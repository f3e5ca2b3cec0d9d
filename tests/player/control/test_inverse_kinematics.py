"""Leg IK: reaches foot targets; v^d and a^d agree with finite differences of the kinematics."""

import numpy as np
import pinocchio as pin
import pytest

from models.robot_model import ARM_FOLDED
from player.control.exceptions import UnreachableFootError
from player.control.inverse_kinematics import InverseKinematics, InverseKinematicsConfig
from player.control.reference import WholeBodyReference


def feet_positions(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([data.oMf[robot.frame_id(f)].translation for f in robot.foot_frames])


def random_reference(robot, rng):
    """A reachable reference: feet of a perturbed standing posture, base moved a little."""
    q_true = robot.standing_configuration(yaw=rng.uniform(-np.pi, np.pi))
    q_true[7:19] += rng.uniform(-0.2, 0.2, 12)
    rotation = pin.Quaternion(q_true[3:7]).toRotationMatrix() @ pin.utils.rpyToMatrix(
        *rng.uniform(-0.1, 0.1, 3)
    )
    q_true[3:7] = pin.Quaternion(rotation).coeffs()
    reference = WholeBodyReference(
        position_base_in_world=q_true[:3],
        rotation_base_to_world=rotation,
        stance=np.array([True, True, True, False]),
        position_feet_in_world=feet_positions(robot, q_true),
        velocity_feet_in_world=rng.normal(0.0, 0.3, (4, 3)),
        acceleration_feet_in_world=rng.normal(0.0, 1.0, (4, 3)),
        velocity_base_in_world=rng.normal(0.0, 0.2, 3),
        angular_velocity_base_in_world=rng.normal(0.0, 0.3, 3),
        acceleration_base_in_world=rng.normal(0.0, 1.0, 3),
    )
    return reference, q_true


def test_reaches_foot_targets_from_the_standing_posture(robot):
    rng = np.random.default_rng(8)
    ik = InverseKinematics(robot, InverseKinematicsConfig())
    for _ in range(5):
        reference, q_true = random_reference(robot, rng)
        ik.reset(robot.standing_configuration())
        ik.solve(reference, q_true)
        np.testing.assert_allclose(
            feet_positions(robot, ik.q_d), reference.position_feet_in_world, atol=1e-6
        )
        np.testing.assert_allclose(ik.q_d[:3], reference.position_base_in_world)
        folded = [ik.q_d[robot.joint_q_index(n)] for n in ARM_FOLDED if n != "arm_wheel_joint"]
        np.testing.assert_allclose(
            folded, [ARM_FOLDED[n] for n in ARM_FOLDED if n != "arm_wheel_joint"]
        )


@pytest.mark.parametrize("speed", [1e-3, 1e-4])  # [m / tick]: several steps, or one
def test_tracks_a_moving_target(robot, speed):
    """The closed form follows a moving reference to 1 um, tick after tick."""
    rng = np.random.default_rng(9)
    reference, q_true = random_reference(robot, rng)
    ik = InverseKinematics(robot)
    ik.reset(q_true)
    for k in range(50):
        shifted = WholeBodyReference(
            position_base_in_world=reference.position_base_in_world + [0.0, speed * k, 0.0],
            rotation_base_to_world=reference.rotation_base_to_world,
            stance=reference.stance,
            position_feet_in_world=reference.position_feet_in_world,
        )
        ik.solve(shifted, q_true)
        reached = feet_positions(robot, ik.q_d)
        assert np.abs(reached - shifted.position_feet_in_world).max() < 1e-6


def test_velocities_and_accelerations_match_finite_differences(robot):
    """p(q^d) moves with the reference foot velocity; J a^d + Jdot v^d is its acceleration."""
    rng = np.random.default_rng(10)
    ik = InverseKinematics(robot, InverseKinematicsConfig())
    model = robot.model
    for _ in range(3):
        reference, q_true = random_reference(robot, rng)
        ik.reset(q_true)
        ik.solve(reference, q_true)
        q_d, v_d, a_d = ik.q_d.copy(), ik.v_d.copy(), ik.a_d.copy()
        rotation = reference.rotation_base_to_world
        np.testing.assert_allclose(rotation @ v_d[:3], reference.velocity_base_in_world)
        np.testing.assert_allclose(rotation @ v_d[3:6], reference.angular_velocity_base_in_world)
        step = 1e-6
        velocity = (
            feet_positions(robot, pin.integrate(model, q_d, v_d * step))
            - feet_positions(robot, pin.integrate(model, q_d, -v_d * step))
        ) / (2 * step)
        np.testing.assert_allclose(velocity, reference.velocity_feet_in_world, atol=1e-6)
        # Acceleration: second difference along the path q(t) = q_d (+) (v_d t + a_d t^2 / 2).
        step = 1e-4
        along = [
            feet_positions(robot, pin.integrate(model, q_d, v_d * t + a_d * t * t / 2))
            for t in (-step, 0.0, step)
        ]
        acceleration = (along[0] - 2 * along[1] + along[2]) / step**2
        np.testing.assert_allclose(acceleration, reference.acceleration_feet_in_world, atol=1e-4)


def test_an_unreachable_foot_target_names_the_leg(robot):
    rng = np.random.default_rng(11)
    reference, q_true = random_reference(robot, rng)
    feet = reference.position_feet_in_world.copy()
    feet[2, 2] -= 0.5  # RL foot half a metre below where it stands
    far = WholeBodyReference(
        position_base_in_world=reference.position_base_in_world,
        rotation_base_to_world=reference.rotation_base_to_world,
        stance=reference.stance,
        position_feet_in_world=feet,
    )
    with pytest.raises(UnreachableFootError, match="leg RL"):
        InverseKinematics(robot).solve(far, q_true)
