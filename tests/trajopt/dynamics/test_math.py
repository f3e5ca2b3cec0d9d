"""The math directly: finite differences, symmetry, zero-velocity derivatives, errors."""

from __future__ import annotations

import math
from fractions import Fraction

import casadi as cs
import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from models.robot_description import FOOT_FRAMES, WHEEL_CONTACT_FRAME
from tests.trajopt.dynamics.conftest import TOLERANCE, RandomState, as_array
from trajopt.dynamics import (
    DynamicsConfig,
    DynamicsError,
    KinematicTree,
    RobotDynamics,
    UnknownFrameError,
    UnsupportedJointError,
    configuration_space,
)
from trajopt.dynamics.spatial import SMALL_ANGLE_SQUARED, safe_angle_function
from trajopt.exceptions import TrajoptError

EPS = 1e-6  # [s] finite-difference step along the flow q(t) = integrate(q, v t)
FD_TOLERANCE = 1e-6  # central differences: O(EPS^2) truncation + O(1e-16 / EPS) rounding


def flow(dynamics: RobotDynamics, s: RandomState, t: float) -> np.ndarray:
    return as_array(dynamics.integrate(s.q, s.v * t))


@pytest.mark.parametrize("name", [*FOOT_FRAMES, WHEEL_CONTACT_FRAME, "trunk", "arm_slider"])
def test_jacobian_is_the_derivative_of_position(
    dynamics: RobotDynamics, states: list[RandomState], name: str
) -> None:
    """J v = d/dt p(q(t)) and Jdot v = d/dt (J(q(t)) v) at constant v, by central differences."""
    placement = dynamics.frame_placement(name)
    jacobian = dynamics.frame_jacobian(name)
    for s in states[:5]:
        q_plus, q_minus = flow(dynamics, s, EPS), flow(dynamics, s, -EPS)
        p_dot = (as_array(placement(q_plus)[0]) - as_array(placement(q_minus)[0])) / (2 * EPS)
        R_dot = (np.array(placement(q_plus)[1]) - np.array(placement(q_minus)[1])) / (2 * EPS)
        R = np.array(placement(s.q)[1])
        twist = np.array(jacobian(s.q)) @ s.v
        omega_hat = R_dot @ R.T
        assert np.abs(twist[:3] - p_dot).max() < FD_TOLERANCE
        assert np.abs(twist[3:] - [omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]]).max() < (
            FD_TOLERANCE
        )
        J_dot_v = (np.array(jacobian(q_plus)) - np.array(jacobian(q_minus))) @ s.v / (2 * EPS)
        assert np.abs(as_array(dynamics.frame_drift(name)(s.q, s.v)) - J_dot_v).max() < 1e-5


def test_nonlinear_effects_split(dynamics: RobotDynamics, states: list[RandomState]) -> None:
    """h(q, 0) = g(q); h is g plus a term quadratic in v; rnea = M a + h; M symmetric > 0."""
    for s in states[:10]:
        g = as_array(dynamics.generalized_gravity(s.q))
        h = as_array(dynamics.nonlinear_effects(s.q, s.v))
        h2 = as_array(dynamics.nonlinear_effects(s.q, 2 * s.v))
        M = np.array(dynamics.mass_matrix(s.q))
        assert np.abs(as_array(dynamics.nonlinear_effects(s.q, 0 * s.v)) - g).max() < TOLERANCE
        assert np.abs((h2 - g) - 4 * (h - g)).max() < TOLERANCE * 10
        rnea = as_array(dynamics.inverse_dynamics(s.q, s.v, s.a))
        assert np.abs(rnea - (M @ s.a + h)).max() < TOLERANCE
        assert np.abs(M - M.T).max() == 0.0
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_total_gravity_force_on_base(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    """The base rows of g are the robot's weight expressed in the base frame."""
    mass = pin.computeTotalMass(robot.model)
    for s in states[:5]:
        R = pin.Quaternion(s.q[3:7]).toRotationMatrix()
        g = as_array(dynamics.generalized_gravity(s.q))
        assert np.abs(g[:3] - R.T @ np.array([0.0, 0.0, mass * 9.81])).max() < TOLERANCE


def test_derivatives_are_finite_at_zero_velocity(
    dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    """IPOPT differentiates integrate/difference at dv = 0 and q1 = q0: no NaN, and right."""
    q = cs.SX.sym("q", dynamics.nq)
    dv = cs.SX.sym("dv", dynamics.nv)
    q1 = cs.SX.sym("q1", dynamics.nq)
    d_integrate = cs.Function("d", [q, dv], [cs.jacobian(dynamics.integrate(q, dv), dv)])
    d_difference = cs.Function("d", [q, q1], [cs.jacobian(dynamics.difference(q, q1), q1)])
    s = states[3]
    zero = np.zeros(dynamics.nv)
    analytic = np.array(d_integrate(s.q, zero))
    assert np.isfinite(analytic).all()
    numeric = np.column_stack(
        [
            (
                as_array(dynamics.integrate(s.q, e * EPS))
                - as_array(dynamics.integrate(s.q, -e * EPS))
            )
            / (2 * EPS)
            for e in np.eye(dynamics.nv)
        ]
    )
    assert np.abs(analytic - numeric).max() < FD_TOLERANCE
    jac_difference = np.array(d_difference(s.q, s.q))
    assert np.isfinite(jac_difference).all()
    assert np.abs(jac_difference @ analytic - np.eye(dynamics.nv)).max() < TOLERANCE


def test_mx_build_agrees_with_sx(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    mx = RobotDynamics(robot.model, DynamicsConfig(symbol="MX"))
    s = states[4]
    assert np.abs(np.array(mx.mass_matrix(s.q)) - np.array(dynamics.mass_matrix(s.q))).max() < (
        TOLERANCE
    )
    assert (
        np.abs(
            np.array(mx.inverse_dynamics(s.q, s.v, s.a))
            - np.array(dynamics.inverse_dynamics(s.q, s.v, s.a))
        ).max()
        < TOLERANCE
    )
    assert (
        np.abs(
            np.array(mx.frame_drift("FL_foot")(s.q, s.v))
            - np.array(dynamics.frame_drift("FL_foot")(s.q, s.v))
        ).max()
        < TOLERANCE
    )


def test_opti_with_expand_places_a_foot(robot: RobotModel, dynamics: RobotDynamics) -> None:
    """The intended use: SX functions called on Opti (MX) variables, IPOPT with expand."""
    q0 = robot.standing_configuration()
    foot = dynamics.frame_placement("FL_foot")
    target = as_array(foot(q0)[0]) + np.array([0.05, 0.0, 0.04])  # [m] a step up and forward
    opti = cs.Opti()
    dv = opti.variable(dynamics.nv)
    q = dynamics.integrate(q0, dv)
    opti.subject_to(foot(q)[0] == target)
    opti.subject_to(dv[:6] == 0)  # base fixed: only the leg moves
    opti.minimize(cs.sumsqr(dv))
    opti.solver("ipopt", {"expand": True, "print_time": False}, {"print_level": 0, "sb": "yes"})
    solution = opti.solve()
    q_solved = as_array(solution.value(q))
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_solved)
    reached = data.oMf[robot.model.getFrameId("FL_foot")].translation
    assert np.abs(reached - target).max() < 1e-6


def test_unknown_frame_is_named(dynamics: RobotDynamics) -> None:
    with pytest.raises(UnknownFrameError, match="'FL_toe'"):
        dynamics.frame_jacobian("FL_toe")
    with pytest.raises(TrajoptError, match="'nope'"):  # one base class for all of trajopt
        dynamics.contact_kinematics(["FL_foot", "nope"])


def test_unsupported_joint_is_named() -> None:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(UnsupportedJointError, match="'ball'.*JointModelSpherical"):
        KinematicTree.from_pinocchio(model)


def test_bad_symbol_type_is_refused(robot: RobotModel) -> None:
    with pytest.raises(DynamicsError, match="symbol"):
        RobotDynamics(robot.model, DynamicsConfig(symbol="DM"))  # type: ignore[arg-type]


def test_second_derivatives_at_zero_increment(
    dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    """IPOPT's Hessian at dv = 0 comes from the Taylor branch: it must match the exact one.

    The central difference of the Jacobian uses a step [rad] whose squared norm is above the
    Taylor switch, so the reference comes from the exact formulas.
    """
    step = 1e-3  # [rad] step^2 = 1e-6 > SMALL_ANGLE_SQUARED: exact branch on both sides
    q = cs.SX.sym("q", dynamics.nq)
    dv = cs.SX.sym("dv", dynamics.nv)
    s = states[5]
    for output in (dynamics.integrate(q, dv), dynamics.difference(q, dynamics.integrate(q, dv))):
        weights = cs.DM(np.random.default_rng(0).normal(size=output.shape[0]))
        grad = cs.gradient(cs.dot(weights, output), dv)
        hess = cs.Function("hessian_of_sum", [q, dv], [cs.jacobian(grad, dv)])
        jac_f = cs.Function("gradient_of_sum", [q, dv], [grad])
        zero = np.zeros(dynamics.nv)
        H = np.array(hess(s.q, zero))
        assert np.isfinite(H).all()
        for k in (3, 4, 5):  # the base rotation, where the Taylor branches live
            e = np.zeros(dynamics.nv)
            e[k] = step
            column = (as_array(jac_f(s.q, e)) - as_array(jac_f(s.q, -e))) / (2 * step)
            assert np.abs(H[:, k] - column).max() < 1e-5, k


def _bernoulli(n: int) -> list[Fraction]:
    """B_0 .. B_n exactly, from sum_{k <= m} C(m + 1, k) B_k = 0 (B_1 = -1/2)."""
    numbers = [Fraction(1)]
    for m in range(1, n + 1):
        numbers.append(-sum(math.comb(m + 1, k) * numbers[k] for k in range(m)) / (m + 1))
    return numbers


SERIES_TERMS = 40  # at theta <= 3 rad the first left-out term is below 1e-25 relative
_B = _bernoulli(2 * SERIES_TERMS)
# Power series in s = theta^2, coefficients as exact fractions, from sin, cos and
# x cot x = sum_n (-1)^n 2^2n B_2n x^2n / (2n)!; none of them shares a formula with the
# code's closed forms or two-term series.
POWER_SERIES = {
    "HALF_SINC": [  # sin(t/2) / t
        Fraction((-1) ** k, 2 ** (2 * k + 1) * math.factorial(2 * k + 1))
        for k in range(SERIES_TERMS)
    ],
    "HALF_COS": [  # cos(t/2)
        Fraction((-1) ** k, 2 ** (2 * k) * math.factorial(2 * k)) for k in range(SERIES_TERMS)
    ],
    "V_FIRST": [  # (1 - cos t) / t^2
        Fraction((-1) ** k, math.factorial(2 * k + 2)) for k in range(SERIES_TERMS)
    ],
    "V_SECOND": [  # (t - sin t) / t^3
        Fraction((-1) ** k, math.factorial(2 * k + 3)) for k in range(SERIES_TERMS)
    ],
    "V_INVERSE_SECOND": [  # (1 - (t/2) cot(t/2)) / t^2
        -((-1) ** n) * _B[2 * n] / math.factorial(2 * n) for n in range(1, SERIES_TERMS + 1)
    ],
}
# The closed forms that cancel: (t - sin t) and 1 - (t/2) cot(t/2) are O(t^2) smaller
# than their terms, so rounding is amplified by kappa = 1 / (t^2 f(t)) (~6 / t^2 and
# ~12 / t^2 near zero); the other closed forms do not cancel (kappa = 1).
CANCELLING = ("V_SECOND", "V_INVERSE_SECOND")
MACHINE_EPSILON = float(np.finfo(float).eps)  # [-] 2^-52


def _power_series(name: str, s: Fraction) -> Fraction:
    return sum(c * s**k for k, c in enumerate(POWER_SERIES[name]))


@pytest.mark.parametrize("name", list(POWER_SERIES))
def test_taylor_series_match_the_exact_functions(name: str) -> None:
    """Each angle function against its power series summed exactly (rational arithmetic):
    the two-term Taylor branch below the switch to rounding, the closed form above it,
    just past the switch and far from it, to rounding times its cancellation factor.

    Measured: the Taylor branches within 0.8 eps; the closed forms within 0.5 eps
    (HALF_*, V_FIRST), and the cancelling ones 1.8e-8 (V_SECOND) and 8.3e-8
    (V_INVERSE_SECOND) relative just past the switch, theta = 1e-4 rad. V and V^-1 multiply
    them by theta^2, so integrate and difference lose nothing there beyond rounding.
    """
    exact, taylor = getattr(configuration_space, name)
    for t2 in (0.0, 0.25 * SMALL_ANGLE_SQUARED, 0.99 * SMALL_ANGLE_SQUARED):
        expected = float(_power_series(name, Fraction(t2)))
        assert abs(float(taylor(t2)) - expected) <= 2 * MACHINE_EPSILON * abs(expected), t2
    for t in (math.sqrt(1.01 * SMALL_ANGLE_SQUARED), 1e-3, 0.1, 0.5, 1.0, 2.0, 3.0):
        reference = _power_series(name, Fraction(t) ** 2)
        kappa = float(1 / (Fraction(t) ** 2 * reference)) if name in CANCELLING else 1.0
        expected = float(reference)
        assert abs(float(exact(t)) - expected) <= 2 * MACHINE_EPSILON * kappa * abs(expected), t


@pytest.mark.parametrize("name", list(POWER_SERIES))
def test_the_switch_takes_the_series_below_and_the_closed_form_above(name: str) -> None:
    exact, taylor = getattr(configuration_space, name)
    t2 = cs.SX.sym("t2")
    branches = [safe_angle_function(t2, exact, taylor), taylor(t2), exact(cs.sqrt(t2))]
    evaluate = cs.Function("branches", [t2], branches)
    for t2_value, branch in ((0.99 * SMALL_ANGLE_SQUARED, 1), (1.01 * SMALL_ANGLE_SQUARED, 2)):
        values = [float(v) for v in evaluate(t2_value)]
        assert values[0] == values[branch], (t2_value, values)


def test_atan_series_matches_atan2() -> None:
    for s2 in (0.99 * SMALL_ANGLE_SQUARED, 0.25 * SMALL_ANGLE_SQUARED):
        s = np.sqrt(np.longdouble(s2))
        for w in (np.sqrt(1 - np.longdouble(s2)), np.longdouble(0.5)):
            expected = float(2 * np.arctan2(s, w) / s)
            got = float(configuration_space.atan_ratio_series(s2, float(w)))
            assert abs(got - expected) < 1e-12 * abs(expected)
