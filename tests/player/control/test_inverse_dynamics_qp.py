"""The inverse-dynamics QP: constraints at its optimum, agreement with cvxpy, infeasibility."""

import math

import cvxpy as cp
import numpy as np
import pytest

from models.column import default_column
from player.control.contact_dynamics import ContactDynamics
from player.control.exceptions import InfeasibleQPError
from player.control.inverse_dynamics_qp import InverseDynamicsConfig, InverseDynamicsQP
from player.exceptions import PlayerError
from tests.player.control.conftest import random_standing_state

FRICTION = default_column().friction


def random_problems(robot, count, seed):
    """(terms, qdd_desired, stance) at random standing states, 4- and 3-foot stances."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        q, v = random_standing_state(robot, rng)
        terms = ContactDynamics(robot)
        terms.update(q, v)
        stance = np.ones(4, dtype=bool)
        if k % 2:
            stance[rng.integers(4)] = False
        yield terms, rng.normal(0.0, 2.0, robot.nv), stance


def check_solution(robot, qp, terms, stance, solution, tol=1e-6):
    config = qp.config
    forces = solution.force_feet_in_world
    residual = (
        terms.M @ solution.qdd
        + terms.h
        - robot.selection.T @ solution.tau
        - terms.J.T @ forces.ravel()
    )
    assert np.abs(residual).max() < tol, "dynamics equality violated"
    contact = (terms.J @ solution.qdd + terms.Jdot_v).reshape(4, 3)
    assert np.abs(contact[stance]).max() < tol, "a stance foot accelerates"
    assert np.abs(forces[~stance]).max(initial=0.0) < tol, "a swing foot carries force"
    tangential = np.linalg.norm(forces[:, :2], axis=1)
    assert np.all(tangential <= FRICTION * forces[:, 2] + tol), "outside the friction cone"
    assert np.all(forces[stance, 2] >= config.force_normal_min - tol)
    assert np.all(np.abs(solution.tau) <= robot.tau_max + tol), "torque limit exceeded"


def test_optimum_satisfies_dynamics_contacts_and_cones(robot):
    qp = InverseDynamicsQP(robot, FRICTION)
    for terms, qdd_desired, stance in random_problems(robot, 20, seed=4):
        qp.build(terms, qdd_desired, stance)
        check_solution(robot, qp, terms, stance, qp.solve())


def cvxpy_solution(robot, qp, terms, qdd_desired, stance):
    """The paper's problem in (qdd, tau, F), written out independently of the controller."""
    config, nv = qp.config, robot.nv
    weights = np.full(nv, config.weight_acceleration_joint)
    weights[:6] = config.weight_acceleration_base
    weights[robot.joint_v_index("arm_wheel_joint")] = config.weight_acceleration_wheel
    qdd, tau, force = cp.Variable(nv), cp.Variable(robot.tau_max.size), cp.Variable((4, 3))
    mu = FRICTION / math.sqrt(2.0)
    constraints = [
        terms.M @ qdd + terms.h
        == robot.selection.T @ tau + terms.J.T @ cp.reshape(force, 12, order="C"),
        cp.abs(tau) <= robot.tau_max,
        cp.abs(force[:, 0]) <= mu * force[:, 2],
        cp.abs(force[:, 1]) <= mu * force[:, 2],
    ]
    for i in range(4):
        if stance[i]:
            rows = slice(3 * i, 3 * i + 3)
            constraints += [
                terms.J[rows] @ qdd + terms.Jdot_v[rows] == 0,
                force[i, 2] >= config.force_normal_min,
                force[i, 2] <= config.force_normal_max,
            ]
        else:
            constraints.append(force[i] == 0)
    cost = (
        cp.sum(cp.multiply(weights, cp.square(qdd_desired - qdd)))
        + config.weight_torque * cp.sum_squares(tau)
        + config.weight_force * cp.sum_squares(force)
    )
    problem = cp.Problem(cp.Minimize(cost), constraints)
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert problem.status == cp.OPTIMAL
    return qdd.value, tau.value, force.value


def test_matches_cvxpy_on_the_full_problem(robot):
    qp = InverseDynamicsQP(robot, FRICTION)
    for terms, qdd_desired, stance in random_problems(robot, 6, seed=5):
        qp.build(terms, qdd_desired, stance)
        solution = qp.solve()
        qdd, tau, force = cvxpy_solution(robot, qp, terms, qdd_desired, stance)
        np.testing.assert_allclose(solution.qdd, qdd, atol=1e-6)
        np.testing.assert_allclose(solution.tau, tau, atol=1e-4)
        np.testing.assert_allclose(solution.force_feet_in_world, force, atol=1e-4)


def test_warm_started_solver_survives_stance_changes(robot):
    """Switching stance sets every tick (one solver per set) still solves every problem."""
    qp = InverseDynamicsQP(robot, FRICTION)
    for terms, qdd_desired, stance in random_problems(robot, 40, seed=6):
        qp.build(terms, qdd_desired, stance)
        check_solution(robot, qp, terms, stance, qp.solve())


def test_infeasible_problem_raises_with_the_problem(robot):
    """Normal forces of at least 400 N per foot need more torque than the motors have."""
    config = InverseDynamicsConfig(force_normal_min=400.0, force_normal_max=500.0)
    qp = InverseDynamicsQP(robot, FRICTION, config)
    terms, qdd_desired, stance = next(random_problems(robot, 1, seed=7))
    qp.build(terms, qdd_desired, stance)
    with pytest.raises(InfeasibleQPError) as caught:
        qp.solve()
    assert isinstance(caught.value, PlayerError)
    assert caught.value.problem.H.shape == (qp.n, qp.n)
    assert caught.value.problem.H is not qp.problem.H
    assert "PRIMAL_INFEASIBLE" in caught.value.status or "MAX_ITER" in caught.value.status


def test_bounded_optimum_matches_proxsuite(robot):
    """Where bounds are active (here each foot must push >= 45 N), the quadprog path gives
    the optimum of the same QP as proxsuite at a tight tolerance."""
    import proxsuite

    config = InverseDynamicsConfig(force_normal_min=45.0)
    qp = InverseDynamicsQP(robot, FRICTION, config)
    bounded = 0
    for terms, qdd_desired, stance in random_problems(robot, 20, seed=8):
        qp.build(terms, qdd_desired, stance)
        solution = qp.solve()
        if solution.iterations == 0:
            continue
        bounded += 1
        p = qp.problem
        n = p.H.shape[0]
        reference = proxsuite.proxqp.dense.QP(n, 0, n + p.C.shape[0])
        reference.settings.eps_abs, reference.settings.eps_rel = 1e-10, 0.0
        rows = np.vstack([np.eye(n), p.C])
        low = np.concatenate([-p.tau_max, p.lower])
        high = np.concatenate([p.tau_max, p.upper])
        reference.init(p.H, p.g, None, None, rows, low, high)
        reference.solve()
        scale = 1.0 + np.abs(reference.results.x).max()
        np.testing.assert_allclose(solution.tau, reference.results.x, atol=1e-6 * scale)
    assert bounded > 0, "no problem had an active bound"
