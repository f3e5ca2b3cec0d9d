"""Solve a built :class:`TransitionProblem` with IPOPT, printing progress per iteration."""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import casadi as cs
import numpy as np

from library.metadata import SolverReport
from trajopt.collocation import TransitionProblem, stance_of_key
from trajopt.exceptions import SolveError
from trajopt.hessian import lagrangian_hessian
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.solution import TransitionGuess, TransitionSolution, global_knot_arrays

# [-] expand the MX graph into SX: slower to build, but each IPOPT iteration is several
# times faster, which pays for itself in every stage (docs/trajopt-tuning.md)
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
        mu_max: [-] cap on the barrier parameter of IPOPT's adaptive mu strategy
            (IPOPT's default 1e5: uncapped). A cap keeps the barrier near a warm start,
            where an uncapped one rises and the clearance rows' multipliers blow up
            (:class:`trajopt.pipeline.PipelineConfig` sets it per stage).
        mumps_pivtol: [-] MUMPS's relative pivot threshold (IPOPT's default 1e-6; IPOPT
            raises it, up to 0.1, when a factorisation is inaccurate). 1e-8 makes each
            factorisation cheaper and *down* take fewer iterations. The price: the last
            bits of an iterate depend on the process's state, likely its heap layout,
            so a stage solved in a fresh process and one solved after other work may
            differ to rounding; a rebuild of the library in fresh processes is
            bit-identical. Measurements: ``docs/trajopt-tuning.md``.
        block_hessian: [-] give IPOPT the Lagrangian Hessian of
            :func:`trajopt.hessian.lagrangian_hessian` (the clearance rows' curvature
            from one block per check point) instead of CasADi's Hessian of the whole
            graph: the same matrix, generated faster, but rounded differently.
            :class:`trajopt.pipeline.PipelineConfig` turns it on for the fine-cover
            stages only (see there).
    """

    max_iter: int = 1500
    tol: float = 1e-6
    constr_viol_tol: float = 1e-7
    acceptable_tol: float = 1e-3
    acceptable_iter: int = 10
    print_level: int = 0
    print_every: int = 10
    mu_max: float = 1e5
    mumps_pivtol: float = 1e-8
    block_hessian: bool = False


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
    return bound_violation(
        np.asarray(value(opti.g)).ravel(),
        np.asarray(value(opti.lbg)).ravel(),
        np.asarray(value(opti.ubg)).ravel(),
    )


def bound_violation(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> float:
    """Largest violation [SI] of ``lbg <= g <= ubg`` (0 when all hold)."""
    return float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))


class _Progress(cs.Callback):
    """IPOPT's iteration callback: a progress line every ``print_every`` iterations.

    ``lbg`` and ``ubg`` are set before each solve (the bounds hold parameters).
    """

    def __init__(self, nx: int, ng: int, np_: int, print_every: int, label: str) -> None:
        cs.Callback.__init__(self)
        self._sizes = {"x": nx, "f": 1, "g": ng, "lam_x": nx, "lam_g": ng, "lam_p": np_}
        self._f, self._g = cs.nlpsol_out().index("f"), cs.nlpsol_out().index("g")
        self.print_every = print_every
        self.lbg = np.zeros(ng)
        self.ubg = np.zeros(ng)
        self.label = label
        self.iteration = 0
        self.construct("progress", {})

    def get_n_in(self) -> int:
        return cs.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return cs.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> cs.Sparsity:
        return cs.Sparsity.dense(self._sizes[cs.nlpsol_out(i)], 1)

    def eval(self, arg: Sequence[cs.DM]) -> list[int]:
        if self.print_every and self.iteration % self.print_every == 0:
            g = np.asarray(arg[self._g]).ravel()
            objective = float(arg[self._f])
            print(
                f"  [{self.label}] iter {self.iteration:4d}  objective {objective:12.6g}  "
                f"infeasibility {bound_violation(g, self.lbg, self.ubg):9.3e}",
                flush=True,
            )
        self.iteration += 1
        return [0]


@dataclass
class PreparedProblem:
    """A built NLP with its IPOPT solver constructed (the expensive step: expanding the
    graph and generating its derivatives), ready for :func:`solve_prepared`.

    Attributes:
        problem: the NLP.
        solver: CasADi's IPOPT ``nlpsol`` of it.
        progress: its iteration callback (kept alive here).
        label: name used in the progress lines.
        build_time: [s] wall time to construct ``solver``.
    """

    problem: TransitionProblem
    solver: cs.Function
    progress: _Progress
    label: str
    build_time: float


# glibc's mallopt parameters, and the values set: allocations below 1 GiB come from the
# heap, and up to 2 GiB of freed heap stays mapped. MUMPS's factor workspace and CasADi's
# work vectors are then reused, not mapped and zero-filled anew at each factorisation or
# evaluation (the gain measured: docs/trajopt-tuning.md).
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
MALLOC_SETTINGS = {M_MMAP_THRESHOLD: 1 << 30, M_TRIM_THRESHOLD: (1 << 31) - 1}  # [B]


def _tune_process() -> None:
    """Settings of this process that IPOPT's speed depends on (idempotent)."""
    # CasADi loads IPOPT's OpenBLAS with its first solver and reads this then. MUMPS's
    # fronts are too small for a second BLAS thread to pay: it spins in the kernel and
    # competes with the next stage built on the other core (docs/trajopt-tuning.md).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    if sys.platform == "linux":
        with contextlib.suppress(OSError, AttributeError):  # not glibc: keep its defaults
            libc = ctypes.CDLL("libc.so.6")
            for parameter, value in MALLOC_SETTINGS.items():
                libc.mallopt(parameter, value)


@contextlib.contextmanager
def interrupt_reraised() -> Iterator[None]:
    """Raise ``KeyboardInterrupt`` after the block if Ctrl-C came during it.

    CasADi checks for Ctrl-C between IPOPT iterations and turns it into a failed solve
    (``NonIpopt_Exception_Thrown``) that returns normally, so the caller would carry on
    with a useless iterate. Only Python's default handler in the main thread is wrapped
    (a child with ``SIG_DFL`` is ended by the signal itself).
    """
    main = threading.current_thread() is threading.main_thread()
    if not main or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return
    interrupted = False

    def note(signum: int, frame: object) -> None:
        nonlocal interrupted
        interrupted = True
        signal.default_int_handler(signum, frame)  # raises: CasADi stops IPOPT

    signal.signal(signal.SIGINT, note)
    try:
        yield
    except Exception as error:  # CasADi may also report it as an error
        if interrupted:
            raise KeyboardInterrupt from error
        raise
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if interrupted:
        raise KeyboardInterrupt


def prepare_problem(
    problem: TransitionProblem,
    knots: KnotFunctions,
    label: str = "",
    config: SolverConfig | None = None,
) -> PreparedProblem:
    """Construct the IPOPT solver of ``problem`` (takes most of a small solve's time)."""
    cfg = config or SolverConfig()
    opti = problem.opti
    tic = time.perf_counter()
    _tune_process()
    progress = _Progress(opti.nx, opti.ng, opti.np, cfg.print_every, label)
    derivatives = {"hess_lag": lagrangian_hessian(problem, knots)} if cfg.block_hessian else {}
    solver = cs.nlpsol(
        "transition",
        "ipopt",
        {"x": opti.x, "p": opti.p, "f": opti.f, "g": opti.g},
        {
            "expand": EXPAND,
            "print_time": False,
            "iteration_callback": progress,
            **derivatives,
            "ipopt": {
                "max_iter": cfg.max_iter,
                "tol": cfg.tol,
                "constr_viol_tol": cfg.constr_viol_tol,
                "acceptable_tol": cfg.acceptable_tol,
                "acceptable_iter": cfg.acceptable_iter,
                "acceptable_constr_viol_tol": cfg.constr_viol_tol,
                "print_level": cfg.print_level,
                "sb": "yes",
                "mu_strategy": "adaptive",
                "mu_max": cfg.mu_max,
                "mumps_pivtol": cfg.mumps_pivtol,
            },
        },
    )
    return PreparedProblem(problem, solver, progress, label, time.perf_counter() - tic)


def solve_prepared(
    prepared: PreparedProblem,
    knots: KnotFunctions,
    guess: TransitionGuess,
    q_start: np.ndarray,
    q_end: np.ndarray | None = None,
) -> TransitionSolution:
    """Solve a prepared NLP from ``guess``; returns the solution (check ``converged``).

    The report's ``solve_time`` is the construction plus the IPOPT run [s].

    Raises:
        SolveError: IPOPT failed with an error before producing an iterate.
        KeyboardInterrupt: Ctrl-C during the IPOPT run (which CasADi would report as a
            failed solve).
    """
    problem, label = prepared.problem, prepared.label
    opti = problem.opti
    opti.set_value(problem.q_start, q_start)
    opti.set_value(problem.q_end, q_start if q_end is None else q_end)
    set_guess(problem, knots, guess)
    at_guess = opti.initial() + opti.value_parameters()
    p = np.asarray(opti.debug.value(opti.p, at_guess)).ravel()
    lbg = np.asarray(opti.debug.value(opti.lbg, at_guess)).ravel()
    ubg = np.asarray(opti.debug.value(opti.ubg, at_guess)).ravel()
    prepared.progress.lbg, prepared.progress.ubg, prepared.progress.iteration = lbg, ubg, 0
    tic = time.perf_counter()
    try:
        with interrupt_reraised():
            result = prepared.solver(x0=opti.debug.value(opti.x, at_guess), p=p, lbg=lbg, ubg=ubg)
    except RuntimeError as error:
        raise SolveError(f"[{label}] IPOPT stopped: {error}", problem) from error
    elapsed = time.perf_counter() - tic
    stats = prepared.solver.stats()
    x = np.asarray(result["x"]).ravel()
    x_sym, p_sym = opti.x, opti.p  # each access builds the vector anew (~30 ms)

    def value(expression: cs.MX | float) -> np.ndarray:
        if not isinstance(expression, cs.MX):
            return np.asarray(expression)
        out = cs.Function("value", [x_sym, p_sym], [expression])(x, p)
        return np.asarray(out) if out.numel() > 1 else np.asarray(float(out))

    report = SolverReport(
        status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)),
        objective=float(result["f"]),
        max_constraint_violation=bound_violation(np.asarray(result["g"]).ravel(), lbg, ubg),
        solve_time=prepared.build_time + elapsed,
    )
    print(
        f"  [{label}] {report.status}: {report.iterations} iterations, built in "
        f"{prepared.build_time:.1f} s, solved in {elapsed:.1f} s, max violation "
        f"{report.max_constraint_violation:.2e}",
        flush=True,
    )
    return extract_solution(problem, value, report)


def solve_problem(
    problem: TransitionProblem,
    knots: KnotFunctions,
    guess: TransitionGuess,
    q_start: np.ndarray,
    q_end: np.ndarray | None = None,
    label: str = "",
    config: SolverConfig | None = None,
) -> TransitionSolution:
    """Construct the solver of ``problem`` and solve it from ``guess``
    (:func:`prepare_problem` then :func:`solve_prepared`)."""
    prepared = prepare_problem(problem, knots, label, config)
    return solve_prepared(prepared, knots, guess, q_start, q_end)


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
