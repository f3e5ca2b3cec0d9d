r"""Continuation in the tray spacing: *down* for another spacing, from the committed one.

The NLP takes the plate geometry as a parameter (:meth:`ManwayScene.as_vector`), so one
fine-cover NLP of *down* (:func:`trajopt.collocation.build_transition_problem`, fixed
start) is built once and solved at spacings :math:`s_0 \to s_1 \to \dots \to s_N`:
:math:`s_0` the seed's (the committed library's, 22 in), :math:`s_N` the column's, each
step at most :data:`CONTINUATION_STEP` and each solve started from the one before.
Only the lower plate moves with :math:`s`: the start pose, on the upper plate, stays the
seed's (its ready stance, ``CollocationConfig.ready_edge_margin`` behind the edge, still
holds), and each solution is :math:`O(\Delta s)` from the next one's optimum.

Why: from the quasi-static keyframes (:func:`trajopt.pipeline.solve_transitions`' path)
the collocation stages of other spacings stalled in local infeasibility, the rear legs
caught on the near box as they came through the hole during ``rear_down`` (24 in: the
rough stage ended ``Infeasible_Problem_Detected`` with RR_foot 2 mm into the near box at
one interval's midpoint; 26 in: the keyframes ended so, the rear legs inside the near
box at ``stand``), while the same NLP seeded by the 22 in solution converged
(``docs/trajopt-tuning.md``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

import library
from library.exceptions import LibraryError
from models import INCH, RobotModel, default_column
from trajopt.export import rotate_base_and_forces
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import YAW_TRANSITION_TO_MANWAY, ManwayScene
from trajopt.schedule import Phase
from trajopt.solution import TransitionGuess, TransitionSolution
from trajopt.solve import solve_prepared
from trajopt.stage_worker import StageSpec, prepare_stage

# [m] largest change of spacing between two solves. Measured (fine cover, full resolution):
# 22 -> 24 in from the committed library in 66 IPOPT iterations, 24 -> 26 in in 85.
CONTINUATION_STEP = 2.0 * INCH


@dataclass(frozen=True, slots=True)
class Seed:
    """A solved *down* at another geometry, to start the continuation from.

    Attributes:
        guess: its values on the per-phase knots (transition frame).
        scene: the geometry it was solved for.
    """

    guess: TransitionGuess
    scene: ManwayScene


def guess_from_trajectory(
    trajectory: library.Trajectory, phases: tuple[Phase, ...]
) -> TransitionGuess:
    """A library transition (manway frame) on the per-phase knots of ``phases``.

    The file stores no accelerations: each knot's is the mean of the velocity differences
    of the intervals beside it [m/s^2, rad/s^2]. At a knot shared by two phases the file's
    torques and forces are the second phase's; the first one ends with them too.

    Raises:
        ValueError: the file's knots or phases are not those of ``phases``.
    """
    n_knots = sum(p.n_intervals for p in phases) + 1
    if len(trajectory.t) != n_knots or len(trajectory.schedule.phases) != len(phases):
        raise ValueError(
            f"{trajectory.name}: {len(trajectory.t)} knots in {len(trajectory.schedule.phases)}"
            f" phases, the schedule has {n_knots} in {len(phases)}"
        )
    q, forces = rotate_base_and_forces(
        np.asarray(trajectory.q), np.asarray(trajectory.contact_forces), -YAW_TRANSITION_TO_MANWAY
    )
    durations = np.array([p.end - p.start for p in trajectory.schedule.phases])
    accelerations, torques, phase_forces, start = [], [], [], 0
    for p, phase in enumerate(phases):
        n = phase.n_intervals
        knots = slice(start, start + n + 1)
        dv = np.diff(np.asarray(trajectory.v[knots]), axis=0) / (durations[p] / n)
        accelerations.append(np.vstack([dv[:1], (dv[1:] + dv[:-1]) / 2, dv[-1:]]))
        torques.append(np.array(trajectory.tau[knots]))
        phase_forces.append(forces[knots].copy())
        start += n
    return TransitionGuess(
        q=q,
        v=np.array(trajectory.v),
        accelerations=tuple(accelerations),
        torques=tuple(torques),
        forces=tuple(phase_forces),
        durations=durations,
    )


def library_seed(
    robot: RobotModel, scene: ManwayScene, phases: tuple[Phase, ...], directory: Path | None = None
) -> Seed | None:
    """The committed *down* (default column) as a seed for ``scene``, or None when it
    cannot serve: ``scene`` differs from the default one in more than its spacing (or not
    at all), or the file is missing, stale or on another schedule (``phases``)."""
    column = default_column()
    default = ManwayScene.from_column(column)
    if scene == default or replace(scene, spacing=default.spacing) != default:
        return None
    try:
        trajectory = library.load(
            "down",
            robot_hash=robot.content_hash,
            column=column,
            directory=directory or library.DATA_DIR,
        )
        return Seed(guess_from_trajectory(trajectory, phases), default)
    except (LibraryError, ValueError) as error:
        print(f"no continuation seed ({error}): down from scratch", flush=True)
        return None


def spacing_steps(start: float, target: float, max_step: float = CONTINUATION_STEP) -> list[float]:
    """Spacings [m] after ``start`` up to ``target``, evenly spaced, at most ``max_step``
    apart; ``[target]`` for a short step."""
    n = max(1, math.ceil(abs(target - start) / max_step - 1e-9))
    return [start + (target - start) * (i + 1) / n for i in range(n)]


def solve_down_continued(
    robot: RobotModel, knots: KnotFunctions, spec: StageSpec, seed: Seed
) -> TransitionSolution:
    """*down* at ``spec.scene`` by continuation from ``seed`` (module docstring).

    Returns the last step's solution; its report counts the iterations of every step and,
    as ``solve_time``, the wall time [s] of the build and every solve. A step that does
    not converge ends the continuation (its solution is returned, not converged).
    """
    tic = time.perf_counter()
    prepared = prepare_stage(robot, knots, spec)
    problem = prepared.problem
    q_start = seed.guess.q[0].copy()
    guess, iterations = seed.guess, 0
    for spacing in spacing_steps(seed.scene.spacing, spec.scene.spacing):
        scene = replace(spec.scene, spacing=spacing)
        print(f"  [{spec.label}] spacing {spacing / INCH:.2f} in ({spacing:.4f} m)", flush=True)
        problem.opti.set_value(problem.geometry, scene.as_vector())
        solution = solve_prepared(prepared, knots, guess, q_start)
        iterations += solution.report.iterations
        if not solution.converged:
            break
        guess = solution.knots
    report = replace(solution.report, iterations=iterations, solve_time=time.perf_counter() - tic)
    return replace(solution, report=report)
