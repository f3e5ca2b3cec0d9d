"""The rigid-body terms against finite differences and pinocchio's own RNEA."""

import numpy as np
import pinocchio as pin

from player.control.contact_dynamics import ContactDynamics
from tests.player.control.conftest import random_standing_state


def feet_positions(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.concatenate([data.oMf[robot.frame_id(f)].translation for f in robot.foot_frames])


def test_jacobian_matches_finite_differences(robot):
    rng = np.random.default_rng(1)
    terms = ContactDynamics(robot)
    for _ in range(5):
        q, v = random_standing_state(robot, rng)
        terms.update(q, v)
        step = 1e-6
        moved = (
            feet_positions(robot, pin.integrate(robot.model, q, v * step))
            - feet_positions(robot, pin.integrate(robot.model, q, -v * step))
        ) / (2 * step)
        np.testing.assert_allclose(terms.J @ v, moved, atol=1e-7)
        np.testing.assert_allclose(
            terms.position_feet_in_world.ravel(), feet_positions(robot, q), atol=1e-12
        )


def test_jdot_v_matches_finite_differences_of_the_jacobian(robot):
    rng = np.random.default_rng(2)
    terms = ContactDynamics(robot)
    other = ContactDynamics(robot)
    for _ in range(5):
        q, v = random_standing_state(robot, rng, speed=1.0)
        terms.update(q, v)
        step = 1e-6
        other.update(pin.integrate(robot.model, q, v * step), v)
        ahead = other.J.copy()
        other.update(pin.integrate(robot.model, q, -v * step), v)
        jdot = (ahead - other.J) / (2 * step)
        np.testing.assert_allclose(terms.Jdot_v, jdot @ v, atol=1e-6)


def test_dynamics_terms_match_rnea(robot):
    rng = np.random.default_rng(3)
    terms = ContactDynamics(robot)
    data = robot.model.createData()
    q, v = random_standing_state(robot, rng, speed=1.0)
    a = rng.normal(size=robot.nv)
    terms.update(q, v)
    np.testing.assert_allclose(terms.M, terms.M.T, atol=1e-12)
    np.testing.assert_allclose(
        terms.M @ a + terms.h, pin.rnea(robot.model, data, q, v, a), atol=1e-9
    )


def test_inverse_inertia_is_the_symmetric_inverse_of_m(robot):
    """pinocchio's articulated-body M^-1, both triangles filled (the QP uses all of it)."""
    terms = ContactDynamics(robot)
    q, v = random_standing_state(robot, np.random.default_rng(4), speed=1.0)
    terms.update(q, v)
    np.testing.assert_allclose(terms.Minv, terms.Minv.T, atol=1e-12)
    np.testing.assert_allclose(terms.Minv @ terms.M, np.eye(robot.nv), atol=1e-9)
