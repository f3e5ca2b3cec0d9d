"""Solve the transitions from scratch: keyframes, then the dynamic NLP, *down* then *up*.

*down*: a quasi-static keyframe problem (the same constraints with v = a = 0, one or two
intervals per phase, the rough collision cover) is solved from the transition-ready pose
repeated; its keyframes, resampled on the manifold, seed the trapezoidal collocation NLP
with the rough cover, whose solution seeds the same NLP with the fine cover (see
:mod:`trajopt.collision_spheres`). *up* starts where *down* ends and ends in the ready
pose; it is seeded with *down* played backwards (q reversed, v negated, a, tau and f as
they are, the schedule reversed). Rigid-body dynamics without friction are reversible
(``rnea(q, -v, a) = rnea(q, v, a)``) and the NLP's constraints and cost read the same
backwards, so that seed is a feasible point of *up* and close to its optimum: IPOPT
needs a few dozen iterations (most of the time is building the NLP).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from models import RobotModel
from trajopt.collocation import build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.guess import constant_guess, resample
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import ManwayScene
from trajopt.schedule import Phase, reversed_schedule
from trajopt.solution import TransitionGuess, TransitionSolution
from trajopt.solve import SolverConfig, solve_problem
from trajopt.transitions import TransitionSpec, coarse, ready_configuration


@dataclass(frozen=True, slots=True)
class PipelineConfig:
    """Resolution and solver settings of a library build.

    Attributes:
        resolution: [-] factor on each phase's ``n_intervals`` (1 = full, 0.5 = coarse).
        collocation: constraint margins and cost weights.
        solver: IPOPT options.
    """

    resolution: float = 1.0
    collocation: CollocationConfig = field(default_factory=CollocationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)


def keyframe_phases(phases: tuple[Phase, ...]) -> tuple[Phase, ...]:
    """One interval per phase, two for the swing phases (a mid-swing keyframe)."""
    return tuple(p.with_intervals(2 if len(p.active) < 5 and p.wheel else 1) for p in phases)


def time_reversed(guess: TransitionGuess) -> TransitionGuess:
    """The same motion played backwards (per-phase arrays and phase order reversed)."""
    return TransitionGuess(
        q=guess.q[::-1].copy(),
        v=-guess.v[::-1],
        accelerations=tuple(a[::-1].copy() for a in reversed(guess.accelerations)),
        torques=tuple(t[::-1].copy() for t in reversed(guess.torques)),
        forces=tuple(f[::-1].copy() for f in reversed(guess.forces)),
        durations=guess.durations[::-1].copy(),
    )


def solve_collocation(
    robot: RobotModel,
    knots: KnotFunctions,
    phases: tuple[Phase, ...],
    scene: ManwayScene,
    stage: CollocationConfig,
    end_mode: str,
    guess: TransitionGuess,
    q_start: np.ndarray,
    q_end: np.ndarray | None,
    label: str,
    solver: SolverConfig,
) -> TransitionSolution:
    """The collocation NLP of ``phases`` with the margins and cover of ``stage``, from
    ``guess``, solved with the IPOPT settings ``solver``."""
    problem = build_transition_problem(
        robot, knots, phases, scene, stage, end_mode, start_mode="fixed"
    )
    return solve_problem(problem, knots, guess, q_start, q_end, label=label, config=solver)


def solve_keyframes(
    robot: RobotModel,
    knots: KnotFunctions,
    scene: ManwayScene,
    spec: TransitionSpec,
    config: PipelineConfig,
    q_start: np.ndarray,
) -> TransitionSolution:
    """Quasi-static keyframes of every phase at once, from ``q_start`` held at every knot."""
    key_phases = keyframe_phases(spec.phases)
    problem = build_transition_problem(
        robot,
        knots,
        key_phases,
        scene,
        config.collocation.rough(),
        spec.end_mode,
        static=True,
        start_mode=spec.start_mode,
    )
    return solve_problem(
        problem,
        knots,
        constant_guess(knots, key_phases, q_start),
        q_start,
        label=f"{spec.name}: keyframes",
        config=config.solver,
    )


def solve_down(
    robot: RobotModel,
    knots: KnotFunctions,
    scene: ManwayScene,
    spec: TransitionSpec,
    config: PipelineConfig,
) -> tuple[TransitionSolution, TransitionSolution]:
    """(keyframe solution, dynamic solution) of *down* from scratch.

    The keyframe problem chooses the ready pose (``spec.start_mode``); the collocation
    NLP starts from exactly that pose. The dynamic solution's report is the fine-cover
    solve's, with the iterations and solve time of both collocation stages.
    """
    q_start = ready_configuration(robot, scene)
    key_phases = keyframe_phases(spec.phases)
    keyframes = solve_keyframes(robot, knots, scene, spec, config, q_start)
    phases = coarse(spec.phases, config.resolution)
    guess = resample(knots, key_phases, keyframes.knots, phases, has_velocity=False)
    stages = []
    for stage in (config.collocation.rough(), config.collocation):
        stages.append(
            solve_collocation(
                robot,
                knots,
                phases,
                scene,
                stage,
                spec.end_mode,
                stages[-1].knots if stages else guess,
                keyframes.q[0],
                None,
                f"{spec.name}: collocation, {stage.cover} cover",
                config.solver,
            )
        )
    rough, fine = stages
    report = replace(
        fine.report,
        iterations=rough.report.iterations + fine.report.iterations,
        solve_time=rough.report.solve_time + fine.report.solve_time,
    )
    solution = replace(fine, report=report)
    return keyframes, solution


def up_phases(spec: TransitionSpec, down: TransitionSolution) -> tuple[Phase, ...]:
    """The schedule of *up*: ``down``'s reversed (its resolution), ``spec``'s duration bounds.

    Raises:
        ValueError: ``spec``'s contacts are not ``down``'s in reverse order.
    """
    phases = reversed_schedule(down.phases)
    if tuple(p.active for p in phases) != tuple(p.active for p in spec.phases):
        raise ValueError(f"{spec.name}: schedule is not the reverse of the down schedule")
    return tuple(replace(p, duration=s.duration) for p, s in zip(phases, spec.phases, strict=True))


def solve_up(
    robot: RobotModel,
    knots: KnotFunctions,
    scene: ManwayScene,
    spec: TransitionSpec,
    down: TransitionSolution,
    config: PipelineConfig,
) -> TransitionSolution:
    """*up* from the end of ``down`` back to the ready pose, seeded by ``down`` reversed."""
    return solve_collocation(
        robot,
        knots,
        up_phases(spec, down),
        scene,
        config.collocation,
        spec.end_mode,
        time_reversed(down.knots),
        down.q[-1].copy(),
        down.q[0].copy(),
        f"{spec.name}: collocation, {config.collocation.cover} cover",
        config.solver,
    )


def pose_summary(q: np.ndarray) -> str:
    """One line: base position [m] and quaternion of a transition-frame pose."""
    return (
        f"base ({q[0]:+.3f}, {q[1]:+.3f}, {q[2]:+.3f}) m quat_xyzw "
        f"({q[3]:+.3f}, {q[4]:+.3f}, {q[5]:+.3f}, {q[6]:+.3f})"
    )
