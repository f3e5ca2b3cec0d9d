"""Solve a built :class:`TransitionProblem` with IPOPT, printing progress per iteration."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as cs
import numpy as np

from library.metadata import SolverReport
from trajopt.collocation import TransitionProblem, stance_of_key
from trajopt.exceptions import SolveError
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.solution import TransitionGuess, TransitionSolution, global_knot_arrays

# [-] expand the MX graph into SX: the fine NLP then takes ~30 s to build (~9 s left as
# MX), and each iteration is 2-3x faster
EXPAND = True


@dataclass(frozen=True, slots=True)
class SolverConfig:
    """IPOPT options.

    Attributes:
        max_iter: [-] iteration limit.
        tol: [-] IPOPT's overall tolerance.
        constr_viol_tol: [SI] IPOPT's tolerance on the (unscaled) constraint violation.
        acceptable_tol: [-] IPOPT stops at "Solved_To_Acceptable_Level" after
            ``acceptable_iter`` iterations within this optimality tolerance, still with
            the constraint violation below ``constr_viol_tol``.
        acceptable_iter: [-] see ``acceptable_tol``.
        print_every: [-] print a progress line every this many iterations (0: never).
        print_level: [-] IPOPT's own output level (0: silent, 5: one line per iteration).
    """

    max_iter: int = 1500
    tol: float = 1e-6
    constr_viol_tol: float = 1e-7
    acceptable_tol: float = 1e-3
    acceptable_iter: int = 10
    print_level: int = 0
    print_every: int = 10


def set_guess(problem: TransitionProblem, knots: KnotFunctions, guess: TransitionGuess) -> None:
    """Initial values of every variable from ``guess``."""
    opti = problem.opti
    opti.set_initial(problem.q, guess.q.T)
    if problem.v is not None:
        opti.set_initial(problem.v, guess.v.T)
    for p, (phase, pv) in enumerate(zip(problem.phases, problem.phase_variables, strict=True)):
        if not problem.static:
            opti.set_initial(pv.acceleration, guess.accelerations[p].T)
            opti.set_initial(pv.duration, float(guess.durations[p]))
        opti.set_initial(pv.torque_scaled, (guess.torques[p] / problem.tau_max).T)
        for c, F in pv.forces_scaled.items():
            opti.set_initial(F, guess.forces[p][:, CONTACTS.index(c), :].T / problem.weight)
        for c in phase.active:
            key = stance_of_key(problem, c, p) if c != "wheel" else None
            if key is not None and key[1] == p:
                P = knots.contact_points_numeric(guess.q[pv.first_knot])
                opti.set_initial(problem.stance_points[key], P[:, CONTACTS.index(c)])


def max_violation(opti: cs.Opti, value: Callable) -> float:
    """Largest violation [SI] of the constraints ``lbg <= g <= ubg`` at the current point."""
    g = np.asarray(value(opti.g)).ravel()
    lbg = np.asarray(value(opti.lbg)).ravel()
    ubg = np.asarray(value(opti.ubg)).ravel()
    return float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))


def solve_problem(
    problem: TransitionProblem,
    knots: KnotFunctions,
    guess: TransitionGuess,
    q_start: np.ndarray,
    q_end: np.ndarray | None = None,
    label: str = "",
    config: SolverConfig | None = None,
) -> TransitionSolution:
    """Solve ``problem`` from ``guess``; returns the solution (check ``converged``).

    Raises:
        SolveError: IPOPT failed with an error before producing an iterate.
    """
    cfg = config or SolverConfig()
    opti = problem.opti
    opti.set_value(problem.q_start, q_start)
    opti.set_value(problem.q_end, q_start if q_end is None else q_end)
    set_guess(problem, knots, guess)

    def progress(iteration: int) -> None:
        if cfg.print_every and iteration % cfg.print_every == 0:
            objective = float(opti.debug.value(opti.f))
            violation = max_violation(opti, opti.debug.value)
            print(
                f"  [{label}] iter {iteration:4d}  objective {objective:12.6g}  "
                f"infeasibility {violation:9.3e}",
                flush=True,
            )

    opti.callback(progress)
    opti.solver(
        "ipopt",
        {"expand": EXPAND, "print_time": False},
        {
            "max_iter": cfg.max_iter,
            "tol": cfg.tol,
            "constr_viol_tol": cfg.constr_viol_tol,
            "acceptable_tol": cfg.acceptable_tol,
            "acceptable_iter": cfg.acceptable_iter,
            "acceptable_constr_viol_tol": cfg.constr_viol_tol,
            "print_level": cfg.print_level,
            "sb": "yes",
            "mu_strategy": "adaptive",
        },
    )
    tic = time.perf_counter()
    try:
        opti.solve()
        value = opti.value
    except RuntimeError as error:
        if "return_status" not in opti.stats():
            raise SolveError(f"[{label}] IPOPT stopped: {error}", problem) from error
        value = opti.debug.value
    elapsed = time.perf_counter() - tic
    stats = opti.stats()
    report = SolverReport(
        status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)),
        objective=float(value(opti.f)),
        max_constraint_violation=max_violation(opti, value),
        solve_time=elapsed,
    )
    opti.callback()
    print(
        f"  [{label}] {report.status}: {report.iterations} iterations, "
        f"{report.solve_time:.1f} s, max violation {report.max_constraint_violation:.2e}",
        flush=True,
    )
    return extract_solution(problem, value, report)


def extract_solution(
    problem: TransitionProblem, value: Callable, report: SolverReport
) -> TransitionSolution:
    """Read every variable's value into a :class:`TransitionSolution`."""
    q = np.asarray(value(problem.q)).T
    nv = q.shape[1] - 1
    v = np.zeros((q.shape[0], nv)) if problem.v is None else np.asarray(value(problem.v)).T
    acc, tau, forces, durations = [], [], [], []
    for phase, pv in zip(problem.phases, problem.phase_variables, strict=True):
        n = phase.n_intervals
        acc.append(
            np.zeros((n + 1, nv))
            if problem.static
            else np.asarray(value(pv.acceleration)).T.reshape(n + 1, nv)
        )
        tau.append(np.asarray(value(pv.torque_scaled)).T.reshape(n + 1, -1) * problem.tau_max)
        f = np.zeros((n + 1, len(CONTACTS), 3))
        for c, F in pv.forces_scaled.items():
            f[:, CONTACTS.index(c), :] = np.asarray(value(F)).T.reshape(n + 1, 3) * problem.weight
        forces.append(f)
        durations.append(float(value(pv.duration)) if not problem.static else pv.duration)
    knots_guess = TransitionGuess(q, v, tuple(acc), tuple(tau), tuple(forces), np.array(durations))
    t, tau_g, forces_g, phase_times = global_knot_arrays(problem.phases, knots_guess)
    return TransitionSolution(
        problem.phases, t, q, v, tau_g, forces_g, phase_times, knots_guess, report
    )
