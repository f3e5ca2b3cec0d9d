"""Solve the transitions from scratch: keyframes, then the dynamic NLP, *down* then *up*.

*down*: a quasi-static keyframe problem (the same constraints with v = a = 0, one or two
intervals per phase, the rough collision cover, no approach phase) is solved from the
transition-ready pose repeated; its keyframes, resampled on the manifold (the approach
phase inserted, held at the wheel's touch-down pose), seed the trapezoidal collocation NLP
with the rough cover, whose solution seeds the same NLP with the fine cover (see
:mod:`trajopt.collision_spheres`). *up* starts where *down* ends and ends in the ready
pose; it is seeded with *down* played backwards (q reversed, v negated, a, tau and f as
they are, the schedule reversed). Rigid-body dynamics without friction are reversible
(``rnea(q, -v, a) = rnea(q, v, a)``) and the NLP's constraints and cost read the same
backwards, so that seed is a feasible point of *up* and close to its optimum.

Given a :class:`trajopt.continuation.Seed` (a solved *down* at another tray spacing),
*down* skips the keyframes and the rough stage: its fine-cover NLP is solved by
continuation in the spacing from the seed (:mod:`trajopt.continuation`); *up* follows as
above.

Building a collocation NLP's solver takes much of a stage's time and needs only the
schedule, so with ``PipelineConfig.background`` each collocation stage of *down* is built
in a child process while the stage before it solves (:mod:`trajopt.stage_worker`): the
rough stage while the keyframes solve, the fine stage while the rough one solves. The
iterates are those of the one-process pipeline (to rounding). *up* is built after *down*,
not beside its fine stage: both are memory-bound and slow each other down.

Each collocation stage caps IPOPT's barrier parameter (``rough_mu_max``, ``fine_mu_max``):
with IPOPT's adaptive default the barrier rises far above the warm start's and the
clearance rows' multipliers blow up. The fine-cover stages (*down*'s second, *up*) get
the block Lagrangian Hessian of :mod:`trajopt.hessian` (the same matrix, generated
faster); the keyframes and the rough stage keep CasADi's Hessian, because their iteration
paths depend on its last bits. The measurements behind these choices are in
``docs/trajopt-tuning.md``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field, replace

import numpy as np

from models import INCH, RobotModel
from trajopt.collocation import build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.continuation import Seed, solve_down_continued
from trajopt.guess import constant_guess, resample
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import ManwayScene
from trajopt.schedule import Phase, reversed_schedule
from trajopt.solution import TransitionGuess, TransitionSolution
from trajopt.solve import SolverConfig, solve_problem
from trajopt.stage_worker import Stage, StageSpec, start_stage
from trajopt.transitions import TransitionSpec, coarse, ready_configuration


@dataclass(frozen=True, slots=True)
class PipelineConfig:
    """Resolution and solver settings of a library build.

    Attributes:
        resolution: [-] factor on each phase's ``n_intervals`` (1 = full, 0.5 = coarse).
        collocation: constraint margins and cost weights.
        solver: IPOPT options.
        background: build each collocation stage's NLP in a child process while the
            stage before it solves (uses a second core; same result).
        rough_mu_max: [-] IPOPT's ``mu_max`` in the rough-cover stage (from the
            keyframes): keeps the barrier near the warm start; of the caps measured
            (0.02 to 0.1) the one with the fewest iterations, and it also converges at
            the tests' 3/4 resolution (``docs/trajopt-tuning.md``).
        fine_mu_max: [-] ``mu_max`` in the fine-cover stage and in *up*, which both start
            from a nearly optimal point: a tighter cap than the rough stage's; of the caps
            measured (1e-4 to 1e-2) the one with the fewest iterations, and to a lower
            objective than IPOPT's default (``docs/trajopt-tuning.md``).
    """

    resolution: float = 1.0
    collocation: CollocationConfig = field(default_factory=CollocationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    background: bool = True
    rough_mu_max: float = 0.03
    fine_mu_max: float = 1e-3


@dataclass(frozen=True, slots=True)
class Transitions:
    """What :func:`solve_transitions` found.

    Attributes:
        keyframes: the quasi-static keyframes of *down* (None when it was solved by
            continuation from a seed).
        down: *down*; its report counts the iterations of both collocation stages (or of
            every continuation step) and, as ``solve_time``, the wall time [s] of the whole
            *down* pipeline (keyframes, both stages and their builds).
        up: *up* (None if not asked for); its ``solve_time`` [s] is its NLP's build plus
            its IPOPT run.
    """

    keyframes: TransitionSolution | None
    down: TransitionSolution
    up: TransitionSolution | None


def keyframe_phases(phases: tuple[Phase, ...]) -> tuple[Phase, ...]:
    """One interval per phase, two for the swing phases (a mid-swing keyframe); no
    approach phase (a quasi-static keyframe tens of milliseconds from the next one would
    be the same pose: :func:`trajopt.guess.resample` inserts them, held)."""
    return tuple(
        p.with_intervals(2 if len(p.active) < 5 and p.wheel else 1)
        for p in phases
        if not p.approach
    )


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


def up_phases(spec: TransitionSpec, down_phases: tuple[Phase, ...]) -> tuple[Phase, ...]:
    """The schedule of *up*: ``down_phases`` reversed (their resolution), ``spec``'s
    duration bounds.

    Raises:
        ValueError: ``spec``'s contacts are not those of ``down_phases`` in reverse order.
    """
    phases = reversed_schedule(down_phases)
    if tuple(p.active for p in phases) != tuple(p.active for p in spec.phases):
        raise ValueError(f"{spec.name}: schedule is not the reverse of the down schedule")
    return tuple(replace(p, duration=s.duration) for p, s in zip(phases, spec.phases, strict=True))


def solve_transitions(
    robot: RobotModel,
    knots: KnotFunctions,
    scene: ManwayScene,
    specs: dict[str, TransitionSpec],
    config: PipelineConfig,
    with_up: bool = True,
    seed: Seed | None = None,
) -> Transitions:
    """*down* from scratch (keyframes, rough-cover then fine-cover collocation), or by
    continuation from ``seed``, and, if ``with_up``, *up* seeded by *down* reversed.

    From scratch the keyframe problem chooses the ready pose
    (``specs["down"].start_mode``) and the collocation NLPs start from exactly that pose;
    by continuation the start pose is the seed's.
    """
    tic = time.perf_counter()
    down_spec = specs["down"]
    phases = coarse(down_spec.phases, config.resolution)

    def stage(name: str, schedule: tuple[Phase, ...], collocation: CollocationConfig) -> StageSpec:
        label = f"{name}: collocation, {collocation.cover} cover"
        end_mode = specs[name].end_mode
        fine = collocation.cover == "fine"
        mu_max = config.fine_mu_max if fine else config.rough_mu_max
        solver = replace(config.solver, mu_max=mu_max, block_hessian=fine)
        return StageSpec(schedule, scene, collocation, end_mode, label, solver)

    fine_spec = stage("down", phases, config.collocation)
    keyframes: TransitionSolution | None = None
    if seed is not None:
        label = f"down: continuation from {seed.scene.spacing / INCH:.1f} in, fine cover"
        down = solve_down_continued(robot, knots, replace(fine_spec, label=label), seed)
    else:
        keyframes, down = _down_from_scratch(robot, knots, scene, specs, config, stage)
        down = replace(down, report=replace(down.report, solve_time=time.perf_counter() - tic))
    up = None
    if with_up:  # built after down (see the module docstring)
        up_spec = stage("up", up_phases(specs["up"], phases), config.collocation)
        with start_stage(robot, knots, up_spec, background=False) as up_stage:
            up = up_stage.solve(time_reversed(down.knots), down.q[-1].copy(), down.q[0].copy())
    return Transitions(keyframes, down, up)


def _down_from_scratch(
    robot: RobotModel,
    knots: KnotFunctions,
    scene: ManwayScene,
    specs: dict[str, TransitionSpec],
    config: PipelineConfig,
    stage: Callable[[str, tuple[Phase, ...], CollocationConfig], StageSpec],
) -> tuple[TransitionSolution, TransitionSolution]:
    """The keyframes and *down* (its report's iterations those of both stages)."""
    down_spec = specs["down"]
    phases = coarse(down_spec.phases, config.resolution)
    rough_spec = stage("down", phases, config.collocation.rough())
    fine_spec = stage("down", phases, config.collocation)
    with ExitStack() as stages:

        def start(spec: StageSpec) -> Stage:
            return stages.enter_context(start_stage(robot, knots, spec, config.background))

        rough_stage = start(rough_spec)  # builds while the keyframes solve
        q_ready = ready_configuration(robot, scene)
        keyframes = solve_keyframes(robot, knots, scene, down_spec, config, q_ready)
        key_phases = keyframe_phases(down_spec.phases)
        guess = resample(knots, key_phases, keyframes.knots, phases, has_velocity=False)
        fine_stage = start(fine_spec)  # builds while the rough stage solves
        q_start = keyframes.q[0]
        rough = rough_stage.solve(guess, q_start)
        fine = fine_stage.solve(rough.knots, q_start)
    report = replace(fine.report, iterations=rough.report.iterations + fine.report.iterations)
    return keyframes, replace(fine, report=report)


def pose_summary(q: np.ndarray) -> str:
    """One line: base position [m] and quaternion of a transition-frame pose."""
    return (
        f"base ({q[0]:+.3f}, {q[1]:+.3f}, {q[2]:+.3f}) m quat_xyzw "
        f"({q[3]:+.3f}, {q[4]:+.3f}, {q[5]:+.3f}, {q[6]:+.3f})"
    )
