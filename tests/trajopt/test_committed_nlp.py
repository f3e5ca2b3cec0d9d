r"""The committed transitions are feasible points of the current NLP: a stale library fails.

For each file the NLP is built as the pipeline builds its last stage
(:func:`trajopt.pipeline.solve_transitions` at the default resolution, fine cover, the
column's scene, *up* between *down*'s end and start poses), the file's values are set as
its decision variables and every constraint row is evaluated; each must hold to IPOPT's
``constr_viol_tol``, with no allowance: the file stores the solver's float64 values, and
turning them back into the transition frame and the NLP's scaling changes them by ~1e-16
relative.

The file does not store every decision variable. Its knots hold ``q``, ``v``, and at a
knot shared by two phases the torques and forces of the phase starting there; the
accelerations are not stored, nor the torques and forces with which each phase but the
last ends. The accelerations are reconstructed phase by phase as the least-squares
solution of the NLP's own rows that involve them,

.. math::

    M(q_k) a_k = S^T \tau_k + \textstyle\sum_c J_c(q_k)^T f_{c,k} - h(q_k, v_k), \qquad
    \tfrac{h_p}{2} (a_k + a_{k+1}) = v_{k+1} - v_k,

(pinocchio's mass matrix, nonlinear effects and contact Jacobians), so those rows are
checked too, the dynamics through their consistency with the integration. The rows that
involve the unstored phase-end torques and forces (the dynamics, torque bounds and
friction rows at each phase's last knot, ~1 % of them) are not evaluated.
"""

from __future__ import annotations

import math

import casadi as cs
import numpy as np
import pinocchio as pin
import pytest

import library
from models import RobotModel, default_column
from models.robot_description import FOOT_FRAMES, FOOT_RADIUS, WHEEL_RADIUS
from tests.library.committed_plans import CONSTR_VIOL_TOL, NAMES, TRAY, WHEEL, phase_plates
from trajopt.collocation import TransitionProblem, build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.pipeline import PipelineConfig, up_phases
from trajopt.scene import YAW_TRANSITION_TO_MANWAY, ManwayScene
from trajopt.schedule import Phase
from trajopt.solution import TransitionGuess
from trajopt.solve import SolverConfig, set_guess
from trajopt.transitions import coarse, ready_configuration, transition_specs

LIBRARY_CONTACT = {"wheel": WHEEL}  # trajopt contact name -> the library's, where they differ
# the body frame whose origin is each contact's sphere or wheel centre, and its radius [m]
CONTACT_BODIES = {f: (f, FOOT_RADIUS) for f in FOOT_FRAMES} | {"wheel": ("arm_wheel", WHEEL_RADIUS)}
SKIPPED_ROWS_MAX = 0.02  # [-] at most this fraction of the rows needs an unstored value


def schedules() -> dict[str, tuple[Phase, ...]]:
    """The schedules the pipeline solves, by library name."""
    specs = transition_specs()
    down = coarse(specs["down"].phases, PipelineConfig().resolution)
    return {"down": down, "up": up_phases(specs["up"], down)}


def in_transition_frame(name: str) -> library.Trajectory:
    """The committed trajectory ``name`` with its base poses and forces in the NLP's frame."""
    c, s = math.cos(-YAW_TRANSITION_TO_MANWAY), math.sin(-YAW_TRANSITION_TO_MANWAY)
    manway_to_transition = np.eye(4)
    manway_to_transition[:2, :2] = [[c, -s], [s, c]]
    return library.transform_trajectory(library.load(name), manway_to_transition, "transition")


def accelerations(
    robot: RobotModel, trajectory: library.Trajectory, phases: tuple[Phase, ...]
) -> tuple[np.ndarray, ...]:
    """Per phase (N_p + 1, nv), the least-squares accelerations (module docstring)."""
    data = robot.model.createData()
    nv, ez = robot.nv, np.array([0.0, 0.0, 1.0])
    out, start = [], 0
    for p, phase in enumerate(phases):
        n = phase.n_intervals
        h = (trajectory.schedule.phases[p].end - trajectory.schedule.phases[p].start) / n
        stored = n + 1 if p + 1 == len(phases) else n  # knots whose tau and f are this phase's
        rows, rhs = [], []
        for k in range(stored):
            q, v = trajectory.q[start + k], trajectory.v[start + k]
            M = pin.crba(robot.model, data, q)
            M = np.triu(M) + np.triu(M, 1).T
            b = robot.selection.T @ trajectory.tau[start + k]
            b -= pin.nonLinearEffects(robot.model, data, q, v)
            pin.computeJointJacobians(robot.model, data, q)
            pin.updateFramePlacements(robot.model, data)
            for contact, f in zip(CONTACTS, trajectory.contact_forces[start + k], strict=True):
                frame, radius = CONTACT_BODIES[contact]
                J = pin.getFrameJacobian(
                    robot.model, data, robot.frame_id(frame), pin.LOCAL_WORLD_ALIGNED
                )
                b += (J[:3] + radius * pin.skew(ez) @ J[3:]).T @ f
            row = np.zeros((nv, (n + 1) * nv))
            row[:, k * nv : (k + 1) * nv] = M
            rows.append(row)
            rhs.append(b)
        for k in range(n):
            row = np.zeros((nv, (n + 1) * nv))
            row[:, k * nv : (k + 2) * nv] = np.hstack([np.eye(nv), np.eye(nv)]) * h / 2
            rows.append(row)
            rhs.append(trajectory.v[start + k + 1] - trajectory.v[start + k])
        solution = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
        out.append(solution.reshape(n + 1, nv))
        start += n
    return tuple(out)


def committed_guess(
    robot: RobotModel, trajectory: library.Trajectory, phases: tuple[Phase, ...]
) -> TransitionGuess:
    """The file's values on the NLP's per-phase knots (unstored phase-end torques and
    forces zero: the rows that use them are skipped)."""
    torques, forces, start = [], [], 0
    for p, phase in enumerate(phases):
        knots = slice(start, start + phase.n_intervals + 1)
        tau, f = np.array(trajectory.tau[knots]), np.array(trajectory.contact_forces[knots])
        if p + 1 < len(phases):
            tau[-1], f[-1] = 0.0, 0.0
        torques.append(tau)
        forces.append(f)
        start += phase.n_intervals
    return TransitionGuess(
        q=np.array(trajectory.q),
        v=np.array(trajectory.v),
        accelerations=accelerations(robot, trajectory, phases),
        torques=tuple(torques),
        forces=tuple(forces),
        durations=np.array([p.end - p.start for p in trajectory.schedule.phases]),
    )


def rows_needing_unstored_values(problem: TransitionProblem) -> np.ndarray:
    """Indices of the constraint rows that depend on a phase-end torque or force."""
    unstored = []
    for phase, variables in zip(problem.phases[:-1], problem.phase_variables[:-1], strict=True):
        n = phase.n_intervals
        unstored.append(variables.torque_scaled[:, n])
        unstored += [F[:, n] for F in variables.forces_scaled.values()]
    opti = problem.opti
    columns = cs.jacobian_sparsity(cs.vertcat(*unstored), opti.x).get_triplet()[1]
    rows, cols = cs.jacobian_sparsity(opti.g, opti.x).get_triplet()
    return np.unique(np.asarray(rows)[np.isin(cols, columns)])


def test_the_tolerances_are_the_optimisers() -> None:
    """The library tests' tolerance is IPOPT's, the NLP's friction is the column's, and the
    files' contacts are the NLP's, in its order."""
    assert SolverConfig().constr_viol_tol == CONSTR_VIOL_TOL
    assert CollocationConfig().friction == default_column().friction
    assert tuple(LIBRARY_CONTACT.get(c, c) for c in CONTACTS) == library.CONTACT_NAMES


@pytest.mark.parametrize("name", NAMES)
def test_the_schedule_is_the_pipelines(name: str) -> None:
    """Same phases, contacts, plates and knots per phase as the schedule solved now."""
    trajectory, phases = library.load(name), schedules()[name]
    assert len(trajectory.schedule.phases) == len(phases)
    plates = phase_plates(trajectory)
    for p, (stored, phase) in enumerate(zip(trajectory.schedule.phases, phases, strict=True)):
        expected = {LIBRARY_CONTACT.get(c, c): phase.surface_of(c) for c in phase.active}
        assert plates[p] == expected, phase.name
        inside = (trajectory.t >= stored.start - 1e-9) & (trajectory.t <= stored.end + 1e-9)
        assert inside.sum() == phase.n_intervals + 1, phase.name


@pytest.mark.parametrize("name", NAMES)
def test_the_nlp_holds_at_the_committed_solution(
    robot: RobotModel, knots: KnotFunctions, name: str
) -> None:
    column = default_column()
    scene = ManwayScene.from_column(column)
    scene.check_column(column, TRAY)
    spec, phases = transition_specs()[name], schedules()[name]
    trajectory = in_transition_frame(name)
    problem = build_transition_problem(
        robot, knots, phases, scene, CollocationConfig(), spec.end_mode, start_mode=spec.start_mode
    )
    opti = problem.opti
    if name == "up":  # from where down ends to where it starts, as the pipeline solves it
        down = in_transition_frame("down")
        q_start, q_end = down.q[-1], down.q[0]
    else:  # the ready start imposes the seed's lateral position, level and arm pose
        q_start = q_end = ready_configuration(robot, scene)
    opti.set_value(problem.q_start, q_start)
    opti.set_value(problem.q_end, q_end)
    set_guess(problem, knots, committed_guess(robot, trajectory, phases))
    at = opti.initial() + opti.value_parameters()
    g = np.asarray(opti.debug.value(opti.g, at)).ravel()
    lower = np.asarray(opti.debug.value(opti.lbg, at)).ravel()
    upper = np.asarray(opti.debug.value(opti.ubg, at)).ravel()
    violation = np.maximum(np.maximum(lower - g, g - upper), 0.0)
    skipped = rows_needing_unstored_values(problem)
    assert 0 < len(skipped) <= SKIPPED_ROWS_MAX * len(g)
    violation[skipped] = 0.0
    worst = int(np.argmax(violation))
    assert violation[worst] <= CONSTR_VIOL_TOL, (
        f"{name}: row {worst} of {len(g)} violated by {violation[worst]:.3e}: "
        f"{opti.debug.g_describe(worst)}"
    )
