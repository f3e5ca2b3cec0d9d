"""Collocation stages whose NLP is built ahead, on the other core, while earlier ones solve.

Constructing the IPOPT solver of a collocation NLP (expanding the graph to SX and
generating its Jacobian and Hessian) takes much of a stage's time and needs nothing but
the schedule, the scene and the settings; the stage before it needs its CPU time to
solve, not to build. :class:`BackgroundStage` builds its NLP in a child process as soon
as it is created and solves it there when :meth:`Stage.solve` sends the guess: the
solution comes back by pipe (the solver itself cannot be moved: serialised it is about a
gigabyte). The child rebuilds the robot model and its CasADi functions and runs
exactly the code of :class:`LocalStage`, which builds in this process when asked to
solve, so both give the same iterates (to the last bit in a fresh process; to rounding
in one that ran other work before, see :class:`trajopt.solve.SolverConfig`).

The child is started with ``spawn`` (a fresh interpreter: forking a process that may
hold threads is unsafe); it prints its progress lines to the same terminal. Ctrl-C (a
``SIGINT`` to the terminal's process group) ends a child at once, even inside CasADi's
C++ code, where Python would only raise ``KeyboardInterrupt`` once the build returns:
the child holds nothing to clean up, and the parent, which owns every file, raises
``KeyboardInterrupt`` and ends the children it still has as it unwinds.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import multiprocessing.connection
import signal
import traceback
from dataclasses import dataclass
from types import TracebackType

import numpy as np

from models import RobotModel
from trajopt.collocation import build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.exceptions import SolveError, TrajoptError
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import ManwayScene
from trajopt.schedule import Phase
from trajopt.solution import TransitionGuess, TransitionSolution
from trajopt.solve import PreparedProblem, SolverConfig, prepare_problem, solve_prepared


@dataclass(frozen=True, slots=True)
class StageSpec:
    """Everything that defines one collocation NLP and its solver (all picklable).

    Attributes:
        phases: the contact schedule at the stage's resolution.
        scene: plate geometry.
        collocation: margins, cover and weights.
        end_mode: see :func:`trajopt.collocation.build_transition_problem`.
        label: name in the progress lines.
        solver: IPOPT settings.
    """

    phases: tuple[Phase, ...]
    scene: ManwayScene
    collocation: CollocationConfig
    end_mode: str
    label: str
    solver: SolverConfig


def prepare_stage(robot: RobotModel, knots: KnotFunctions, spec: StageSpec) -> PreparedProblem:
    """Build the NLP of ``spec`` and construct its solver."""
    problem = build_transition_problem(
        robot, knots, spec.phases, spec.scene, spec.collocation, spec.end_mode, start_mode="fixed"
    )
    return prepare_problem(problem, knots, spec.label, spec.solver)


class Stage:
    """A collocation stage: :meth:`solve` it from a guess, once; then :meth:`close` it."""

    spec: StageSpec

    def solve(
        self, guess: TransitionGuess, q_start: np.ndarray, q_end: np.ndarray | None = None
    ) -> TransitionSolution:
        """Solve from ``guess`` with the boundary poses ``q_start`` (and ``q_end``)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the stage holds (its child process, if any)."""

    def __enter__(self) -> Stage:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()


class LocalStage(Stage):
    """Built and solved in this process, when :meth:`solve` is called."""

    def __init__(self, robot: RobotModel, knots: KnotFunctions, spec: StageSpec) -> None:
        self.robot, self.knots, self.spec = robot, knots, spec

    def solve(
        self, guess: TransitionGuess, q_start: np.ndarray, q_end: np.ndarray | None = None
    ) -> TransitionSolution:
        prepared = prepare_stage(self.robot, self.knots, self.spec)
        return solve_prepared(prepared, self.knots, guess, q_start, q_end)


def _serve(connection: multiprocessing.connection.Connection, spec: StageSpec) -> None:
    """The child: build, wait for the guess, solve, send the solution (or the error)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it (see the module docstring)
    try:
        robot = RobotModel()
        knots = KnotFunctions(robot)
        prepared = prepare_stage(robot, knots, spec)
        request = connection.recv()
        if request is None:  # the caller no longer needs this stage
            return
        guess, q_start, q_end = request
        connection.send(("solution", solve_prepared(prepared, knots, guess, q_start, q_end)))
    except EOFError:  # the caller is gone
        return
    except Exception as error:  # sent to the caller, who raises it with this stage's name
        kind = "solve" if isinstance(error, SolveError) else "error"
        connection.send((kind, f"{type(error).__name__}: {error}\n{traceback.format_exc()}"))
    finally:
        connection.close()


class BackgroundStage(Stage):
    """Built in a child process from the moment it is created; solved there."""

    def __init__(self, spec: StageSpec) -> None:
        self.spec = spec
        context = mp.get_context("spawn")
        self._connection, child_end = context.Pipe()
        self._process = context.Process(
            target=_serve, args=(child_end, spec), name=f"stage {spec.label}", daemon=True
        )
        self._process.start()
        child_end.close()
        print(f"  [{spec.label}] building its NLP in process {self._process.pid}", flush=True)

    @property
    def pid(self) -> int | None:
        """The child process's id."""
        return self._process.pid

    @property
    def running(self) -> bool:
        """Whether the child process is alive."""
        return self._process.is_alive()

    def solve(
        self, guess: TransitionGuess, q_start: np.ndarray, q_end: np.ndarray | None = None
    ) -> TransitionSolution:
        """Send the guess and wait for the child's solution.

        Raises:
            SolveError: IPOPT failed with an error in the child.
            TrajoptError: the child failed otherwise, or died (the message names the stage
                and its exit code).
            KeyboardInterrupt: the child was ended by Ctrl-C before this process saw it.
        """
        label = self.spec.label
        try:
            self._connection.send((guess, q_start, q_end))
            kind, payload = self._connection.recv()
        except (EOFError, BrokenPipeError, ConnectionResetError) as error:
            self._process.join(timeout=5.0)
            if self._process.exitcode == -signal.SIGINT:
                raise KeyboardInterrupt from error
            raise TrajoptError(
                f"[{label}] the process building this stage died (exit code "
                f"{self._process.exitcode})"
            ) from error
        if kind == "solve":
            raise SolveError(f"[{label}] {payload}")
        if kind != "solution":
            raise TrajoptError(f"[{label}] failed in its child process: {payload}")
        return payload

    def close(self) -> None:
        """Tell an idle child to stop; end it if it does not."""
        if self._process.is_alive():
            with contextlib.suppress(BrokenPipeError, OSError):  # it may have just ended
                self._connection.send(None)
            self._process.join(timeout=0.5)
        if self._process.is_alive():
            self._process.terminate()
            self._process.join()
        self._connection.close()


def start_stage(
    robot: RobotModel, knots: KnotFunctions, spec: StageSpec, background: bool
) -> Stage:
    """A :class:`BackgroundStage` (``background``) or a :class:`LocalStage` of ``spec``."""
    return BackgroundStage(spec) if background else LocalStage(robot, knots, spec)
