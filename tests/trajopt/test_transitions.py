"""The optimiser, solved from scratch at a coarse resolution, and its solution checked.

The checks recompute everything with pinocchio and numpy, not with the NLP's own CasADi
functions: the dynamics at every knot, the trapezoidal integration, friction cones,
limits, contact placement, rolling without slip, balance, and the collision balls'
clearances at the NLP's check points and margin.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from models.robot_description import FOOT_FRAMES, FOOT_RADIUS, WHEEL_RADIUS
from tests.trajopt.plate_clearance import check_point_clearances
from trajopt.collocation import build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.pipeline import PipelineConfig, solve_transitions, time_reversed, up_phases
from trajopt.scene import ManwayScene
from trajopt.schedule import approached_contacts
from trajopt.solution import TransitionSolution
from trajopt.solve import SolverConfig, max_violation, set_guess
from trajopt.transitions import transition_specs

pytestmark = [pytest.mark.slow, pytest.mark.longest]
RESOLUTION = 1.0  # [-] the library's own (21 intervals): at 3/4 (`--coarse`) the fine stage stalled
# with the ready stance's wider edge margin (22 min in CI), and the full one solves in ~160 s
TOLERANCE = 1e-6  # [SI] constraint violation accepted at the solution
FORCE_TOLERANCE = 1e-4  # [N] forces are NLP variables scaled by m g ~ 160 N


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def solutions(robot: RobotModel) -> dict[str, TransitionSolution]:
    knots = KnotFunctions(robot)
    specs = transition_specs()
    config = PipelineConfig(RESOLUTION)
    found = solve_transitions(robot, knots, ManwayScene(), specs, config)
    assert found.up is not None
    return {"down": found.down, "up": found.up}


@pytest.fixture(params=["down", "up"])
def down(
    request: pytest.FixtureRequest, solutions: dict[str, TransitionSolution]
) -> TransitionSolution:
    """Each transition in turn (named ``down`` for brevity)."""
    return solutions[request.param]


def _contact_jacobian(robot: RobotModel, data: pin.Data, c: int) -> np.ndarray:
    frame, radius = (FOOT_FRAMES[c], FOOT_RADIUS) if c < 4 else ("arm_wheel", WHEEL_RADIUS)
    J = pin.getFrameJacobian(robot.model, data, robot.frame_id(frame), pin.LOCAL_WORLD_ALIGNED)
    return J[:3] + radius * pin.skew(np.array([0.0, 0.0, 1.0])) @ J[3:]


def _contact_point(robot: RobotModel, data: pin.Data, c: int) -> np.ndarray:
    frame, radius = (FOOT_FRAMES[c], FOOT_RADIUS) if c < 4 else ("arm_wheel", WHEEL_RADIUS)
    return data.oMf[robot.frame_id(frame)].translation - np.array([0.0, 0.0, radius])


def _phase_knots(solution: TransitionSolution):
    """(phase, k, q, v, a, tau, f, h) at every knot of every phase."""
    start = 0
    for p, phase in enumerate(solution.phases):
        h = solution.knots.durations[p] / phase.n_intervals
        for k in range(phase.n_intervals + 1):
            j = start + k
            yield (
                phase,
                k,
                solution.q[j],
                solution.v[j],
                solution.knots.accelerations[p][k],
                solution.knots.torques[p][k],
                solution.knots.forces[p][k],
                h,
            )
        start += phase.n_intervals


def test_ipopt_converges_to_a_feasible_point(down: TransitionSolution) -> None:
    assert down.converged, down.report
    assert down.report.max_constraint_violation < TOLERANCE


def test_down_goes_from_the_upper_to_the_lower_plate(
    robot: RobotModel, solutions: dict[str, TransitionSolution]
) -> None:
    """All four feet on the upper plate at the start of *down*, on the lower one at its end;
    *up* is the reverse, starting in *down*'s end pose (an equality constraint, so to
    IPOPT's constraint tolerance: 1.1e-9 off in one joint was seen) and ending in its start
    pose."""
    knots = KnotFunctions(robot)
    spacing = ManwayScene().spacing
    down, up = solutions["down"], solutions["up"]
    np.testing.assert_allclose(knots.contact_points_numeric(down.q[0])[2, :4], 0.0, atol=1e-6)
    np.testing.assert_allclose(knots.contact_points_numeric(down.q[-1])[2, :4], -spacing, atol=1e-6)
    np.testing.assert_allclose(up.q[0], down.q[-1], rtol=0, atol=SolverConfig().constr_viol_tol)
    wheel = robot.joint_q_index("arm_wheel_joint")
    keep = [i for i in range(robot.nq) if i != wheel]
    np.testing.assert_allclose(up.q[-1][keep], down.q[0][keep], atol=1e-6)


def test_dynamics_hold_at_every_knot(robot: RobotModel, down: TransitionSolution) -> None:
    data = robot.model.createData()
    for phase, _, q, v, a, tau, f, _ in _phase_knots(down):
        pin.computeJointJacobians(robot.model, data, q)
        pin.updateFramePlacements(robot.model, data)
        residual = pin.rnea(robot.model, data, q, v, a) - robot.selection.T @ tau
        for c in range(len(CONTACTS)):
            residual -= _contact_jacobian(robot, data, c).T @ f[c]
        assert np.abs(residual).max() < 1e-5, phase.name
        inactive = [i for i, c in enumerate(CONTACTS) if c not in phase.active]
        assert np.all(f[inactive] == 0.0)


def test_trapezoidal_integration(robot: RobotModel, down: TransitionSolution) -> None:
    start = 0
    for p, phase in enumerate(down.phases):
        h = down.knots.durations[p] / phase.n_intervals
        acc = down.knots.accelerations[p]
        for k in range(phase.n_intervals):
            j = start + k
            q_next = pin.integrate(robot.model, down.q[j], h / 2 * (down.v[j] + down.v[j + 1]))
            np.testing.assert_allclose(down.q[j + 1], q_next, atol=1e-6)
            np.testing.assert_allclose(
                down.v[j + 1], down.v[j] + h / 2 * (acc[k] + acc[k + 1]), atol=1e-6
            )
        start += phase.n_intervals


def test_friction_limits_and_contacts(robot: RobotModel, down: TransitionSolution) -> None:
    data = robot.model.createData()
    scene = ManwayScene()
    mu = 0.4
    for phase, _, q, v, _, tau, f, _ in _phase_knots(down):
        assert np.all(np.abs(tau) <= robot.tau_max + 1e-6)
        assert np.all(q[7:] >= robot.q_lower - 1e-6) and np.all(q[7:] <= robot.q_upper + 1e-6)
        assert np.all(np.abs(v[6:]) <= robot.v_max + 1e-6)
        pin.computeJointJacobians(robot.model, data, q)
        pin.updateFramePlacements(robot.model, data)
        for c, name in enumerate(CONTACTS):
            if name not in phase.active:
                continue
            assert f[c, 2] >= -FORCE_TOLERANCE
            assert np.hypot(f[c, 0], f[c, 1]) <= mu * f[c, 2] + FORCE_TOLERANCE
            height = 0.0 if phase.surface_of(name) == "upper" else -scene.spacing
            assert _contact_point(robot, data, c)[2] == pytest.approx(height, abs=1e-6)
            if name == "wheel":  # rolling without slip: no tangential velocity
                slip = _contact_jacobian(robot, data, c) @ v
                assert np.abs(slip[:2]).max() < 1e-6


def test_balance(robot: RobotModel, down: TransitionSolution) -> None:
    data = robot.model.createData()
    for phase, _, q, *_ in _phase_knots(down):
        pin.framesForwardKinematics(robot.model, data, q)
        com = pin.centerOfMass(robot.model, data, q)[:2]
        corners = [_contact_point(robot, data, CONTACTS.index(c))[:2] for c in phase.polygon]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            edge = b - a
            inside = (edge[0] * (com[1] - a[1]) - edge[1] * (com[0] - a[0])) / np.hypot(*edge)
            assert inside >= 0.02 - 1e-6, phase.name


def test_balls_clear_every_plate_at_the_check_points(
    robot: RobotModel, down: TransitionSolution
) -> None:
    """Every collision ball, the feet's and the wheel's included, ``collision_margin`` clear
    of every plate solid at the NLP's check points (:mod:`tests.trajopt.plate_clearance`),
    but a contact's balls from the solid its contact stands on, where the schedule has it
    touching or brings it there in an approach phase; each row to IPOPT's tolerance."""
    config = CollocationConfig()
    touching: list[set[tuple[str, str]]] = [set() for _ in down.t]
    start = 0
    for p, phase in enumerate(down.phases):
        approached = {(c, plate) for c, plate, _ in approached_contacts(down.phases, p)}
        for j in range(start, start + phase.n_intervals + 1):
            touching[j] |= {(c, phase.surface_of(c)) for c in phase.active} | approached
        start += phase.n_intervals
    found = check_point_clearances(
        robot,
        down.q,
        down.t,
        touching,
        ManwayScene(),
        config.collision_margin,
        config.collision_checks,
        config.far_wall_height,
    )
    assert {c.ball for c in found} >= {*FOOT_FRAMES, "arm_wheel"}
    bad = [c for c in found if c.row < -SolverConfig().constr_viol_tol]
    assert not bad, "; ".join(str(c) for c in bad[:5])


def test_feet_stand_still_when_they_touch_down_and_lift_off(
    robot: RobotModel, down: TransitionSolution
) -> None:
    """At the knot where a foot's contact begins or ends its contact point is at rest
    (pinocchio's Jacobian, not the NLP's): no foot lands or leaves sliding."""
    data = robot.model.createData()
    checked = 0
    for p in range(1, len(down.phases)):
        before, after = down.phases[p - 1], down.phases[p]
        j = sum(ph.n_intervals for ph in down.phases[:p])  # the knot the two phases share
        q, v = down.q[j], down.v[j]
        pin.computeJointJacobians(robot.model, data, q)
        pin.updateFramePlacements(robot.model, data)
        for c, name in enumerate(FOOT_FRAMES):
            if (name in before.active) != (name in after.active):
                checked += 1
                speed = np.linalg.norm(_contact_jacobian(robot, data, c) @ v)
                assert speed < 1e-6, (before.name, after.name, name, speed)
    assert checked == 8  # each foot leaves the upper plate once and lands on the lower once


def test_down_played_backwards_is_a_feasible_point_of_up(
    robot: RobotModel, solutions: dict[str, TransitionSolution]
) -> None:
    """The reason *up* is cheap: its NLP holds at *down* reversed (q reversed, v negated,
    the schedule reversed) to the solver's tolerance, before any iteration."""
    knots = KnotFunctions(robot)
    spec = transition_specs()["up"]
    down = solutions["down"]
    problem = build_transition_problem(
        robot,
        knots,
        up_phases(spec, down.phases),
        ManwayScene(),
        CollocationConfig(),
        spec.end_mode,
    )
    opti = problem.opti
    opti.set_value(problem.q_start, down.q[-1])
    opti.set_value(problem.q_end, down.q[0])
    set_guess(problem, knots, time_reversed(down.knots))
    at_guess = opti.initial() + opti.value_parameters()
    violation = max_violation(opti, lambda e: opti.debug.value(e, at_guess))
    assert violation < TOLERANCE
