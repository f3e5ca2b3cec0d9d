"""Euler integration of accelerations, with leaks and error bounds."""

import numpy as np

from player.control.joint_integrator import JointIntegrator, JointIntegratorConfig


def test_without_leaks_it_is_the_explicit_euler_recursion():
    dt, steps = 1e-3, 200
    config = JointIntegratorConfig(
        velocity_leak_frequency=0.0,
        position_leak_frequency=0.0,
        max_velocity_error=1e9,
        max_position_error=1e9,
    )
    integrator = JointIntegrator(3, dt, config)
    q0, v0, qdd = np.array([0.1, -0.2, 0.3]), np.array([1.0, 0.0, -1.0]), np.array([2.0, -3.0, 0.5])
    integrator.reset(q0, v0)
    for _ in range(steps):
        integrator.step(qdd, q0, v0)  # measured state held: leaks are off, so it is unused
    np.testing.assert_allclose(integrator.v_n, v0 + qdd * dt * steps)
    # sum_{k=1..N} v_k dt with v_k = v0 + k qdd dt
    expected = q0 + v0 * dt * steps + qdd * dt * dt * steps * (steps + 1) / 2
    np.testing.assert_allclose(integrator.q_n, expected)


def test_references_stay_within_the_error_bounds():
    config = JointIntegratorConfig(max_velocity_error=0.5, max_position_error=0.02)
    integrator = JointIntegrator(2, 1e-3, config)
    q, v = np.zeros(2), np.zeros(2)
    integrator.reset(q, v)
    for _ in range(2000):
        integrator.step(np.array([100.0, -100.0]), q, v)
        assert np.all(np.abs(integrator.v_n - v) <= 0.5 + 1e-12)
        assert np.all(np.abs(integrator.q_n - q) <= 0.02 + 1e-12)
    np.testing.assert_allclose(np.abs(integrator.q_n), 0.02)


def test_leaks_pull_the_references_back_to_the_measurement():
    integrator = JointIntegrator(1, 1e-3, JointIntegratorConfig())
    integrator.reset(np.array([0.04]), np.array([0.5]))
    for _ in range(3000):
        integrator.step(np.zeros(1), np.zeros(1), np.zeros(1))
    assert abs(integrator.v_n[0]) < 1e-6
    assert abs(integrator.q_n[0]) < 1e-3
