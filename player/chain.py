"""``play_chain``: walking -> pre-motion -> transition -> post-motion -> walking, one episode.

One MuJoCo episode, one runner, no teleport after the first placement:

1. the robot stands on the start tray ``approach`` behind the pre-motion's first knot
   (beside or ahead of it where behind is outside the tray's safe set; and ``lateral``
   across), at its heading: the walker walks it there under the CBF safety filter and
   footstep replanning;
2. ``pre_<direction>``, ``<direction>`` and ``post_<direction>`` play one after the other,
   each from the state the previous one left. The walker's residual error (the feet a
   few millimetres to centimetres off the entry's first knot, the base within the start
   tolerance) is absorbed by the playback itself: its stance retarget latches each stance
   foot where it really is and blends the correction in over 0.3 s, and a start beyond
   :class:`~player.behaviours.StartTolerance` is refused, naming the offset;
3. the walker of the far tray takes the robot from the post-motion's last knot (the
   walker's nominal stance) and walks it ``walk_out`` sideways, to the side of the far
   tray's centre.

Each stage is judged: the walks by arrival (and, for the walk-in, the next entry's start
tolerance), the three playbacks by :func:`player.verification.criteria.judge` on what
:class:`~player.playback_meter.PlaybackMeter` measured, exactly as ``verify`` judges them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel, base_roll_pitch
from models.rotations import yaw_from_xyzw
from player.backends import Backend, MujocoBackend
from player.behaviours import PlaybackConfig, PlayTrajectory
from player.behaviours.walk_to import WalkTo
from player.locomotion import LocomotionStack
from player.logging import McapLogger
from player.messages import MotorCommand, RobotState
from player.playback_meter import PlaybackMeter
from player.runner import Runner
from player.verification.criteria import VerifyCriteria, judge
from player.verification.gate import VerifiedEntry, verified_entry

DIRECTIONS = ("down", "up")
# [-, m^2] h1 and h2 at the walk-in's start: this much behind the knot, else the side with
# the most, if at least the second
APPROACH_BARRIER, APPROACH_BARRIER_LEAST = 0.3, 0.05


@dataclass(frozen=True, slots=True)
class ChainConfig:
    """The chained episode's layout and bounds.

    Attributes:
        approach: [m] the walk-in starts this far from the pre-motion's first knot.
        lateral: [m] ... and this far across.
        walk_out: [m] the walk on the far tray, sideways towards its centre.
        arrival: [m] a walk's end (measured base) within this of its goal.
        walk_budget: [s] robot time allowed for each walk.
        criteria: the playbacks' bounds (``verify``'s).
        playback: the playbacks' gains and start tolerance.
    """

    approach: float = 0.30
    lateral: float = 0.05
    walk_out: float = 0.30
    arrival: float = 0.05
    walk_budget: float = 60.0
    criteria: VerifyCriteria = field(default_factory=VerifyCriteria)
    playback: PlaybackConfig = field(default_factory=PlaybackConfig)


@dataclass(frozen=True, slots=True)
class StageOutcome:
    """One stage of the chain.

    Attributes:
        name: ``"walk in"``, an entry's name, or ``"walk out"``.
        ok: it met every criterion.
        measured: criterion -> measured value (SI units).
        failures: each failed criterion as ``name: value (bound)``, or the reason.
        start_time: [s] episode time the stage started.
        end_time: [s] ... and ended.
    """

    name: str
    ok: bool
    measured: dict[str, float]
    failures: list[str]
    start_time: float
    end_time: float


def _heading(q: np.ndarray) -> np.ndarray:
    yaw = yaw_from_xyzw(q[3:7])
    return np.array([math.cos(yaw), math.sin(yaw)])


def check_chain(column: ColumnGeometry, direction: str, tray_index: int) -> None:
    """Raise ValueError, naming it, if ``direction`` is not down or up or tray
    ``tray_index`` has no tray below it."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction {direction!r}: expected down or up")
    if not 0 <= tray_index < column.n_trays - 1:
        raise ValueError(
            f"tray {tray_index}: a transition needs a tray below it (the column has trays "
            f"0..{column.n_trays - 1})"
        )


@dataclass(frozen=True, slots=True)
class ChainPlan:
    """The three playbacks of one manway crossing, cleared and ready to play.

    Attributes:
        direction: ``"down"`` or ``"up"``.
        tray: the tray whose manway is crossed.
        entries: the pre-motion, the transition and the post-motion, as cleared by the gate.
        playbacks: their behaviours, in the world frame at ``tray`` and the chosen heading.
        start_tray: the tray the crossing starts on.
        end_tray: ... and ends on.
    """

    direction: str
    tray: int
    entries: tuple[VerifiedEntry, ...]
    playbacks: tuple[PlayTrajectory, ...]
    start_tray: int
    end_tray: int

    @property
    def first(self) -> np.ndarray:
        """(nq,) the pre-motion's first knot (world): the transition-ready pose."""
        return self.playbacks[0].trajectory.q[0]

    @property
    def last(self) -> np.ndarray:
        """(nq,) the post-motion's last knot (world): the walker's stance on the far tray."""
        return self.playbacks[-1].trajectory.q[-1]


def plan_chain(
    robot: RobotModel,
    column: ColumnGeometry,
    direction: str,
    tray_index: int,
    directory: str | Path = library.DATA_DIR,
    allow_unverified: bool = False,
    playback: PlaybackConfig | None = None,
) -> ChainPlan:
    """Load and clear ``pre_<direction>``, ``<direction>``, ``post_<direction>`` for the
    manway of tray ``tray_index``.

    Raises:
        ValueError: ``direction`` is not ``down`` or ``up``, or the tray has none below.
        library.LibraryError: an entry is missing, corrupt or unverified (unless allowed),
            or the three would not join (different headings).
        HeadingError: no heading puts an entry on solid plate there.
    """
    playback = playback or PlaybackConfig()
    check_chain(column, direction, tray_index)
    names = (f"pre_{direction}", direction, f"post_{direction}")
    entries = tuple(
        verified_entry(robot, column, n, tray_index, directory, allow_unverified, playback)
        for n in names
    )
    turned = entries[1].turned
    for entry in entries:
        if entry.turned != turned:
            raise library.LibraryError(
                f"{entry.trajectory.name} plays turned={entry.turned} at tray {tray_index}, "
                f"{direction} turned={turned}: the chain would not join"
            )
    start_tray, end_tray = (
        (tray_index, tray_index + 1) if direction == "down" else (tray_index + 1, tray_index)
    )
    playbacks = tuple(
        PlayTrajectory(robot, column, e.trajectory, tray_index, playback, turned=turned)
        for e in entries
    )
    return ChainPlan(direction, tray_index, entries, playbacks, start_tray, end_tray)


def play_entry(
    runner: Runner,
    backend: Backend,
    robot: RobotModel,
    column: ColumnGeometry,
    entry: VerifiedEntry,
    playback: PlayTrajectory,
    criteria: VerifyCriteria | None = None,
) -> StageOutcome:
    """Play one cleared entry from the runner's state, measured (PlaybackMeter) and judged
    as ``verify`` judges it (on a robot, on what it measures: ``judge``'s
    ``contacts_sensed``)."""
    criteria = criteria or VerifyCriteria()
    assert runner.state is not None
    begin = runner.state.time
    meter = PlaybackMeter(robot, column, playback, backend, begin)
    outer = runner.on_tick

    def on_tick(state: RobotState, command: MotorCommand) -> None:
        meter.on_tick(state)
        if outer is not None:
            outer(state, command)

    runner.on_tick = on_tick
    try:
        result = runner.run(playback)
    finally:
        runner.on_tick = outer
    state = result.state
    measured, failed = judge(meter.outcome(state, result), criteria, entry.trajectory.metadata.kind)
    return StageOutcome(entry.trajectory.name, not failed, measured, failed, begin, state.time)


def play_motions(
    runner: Runner,
    backend: Backend,
    robot: RobotModel,
    column: ColumnGeometry,
    plan: ChainPlan,
    criteria: VerifyCriteria | None = None,
) -> list[StageOutcome]:
    """Play the plan's three entries one after the other (:func:`play_entry`); stops at
    the first that fails."""
    outcomes: list[StageOutcome] = []
    for entry, playback in zip(plan.entries, plan.playbacks, strict=True):
        outcomes.append(play_entry(runner, backend, robot, column, entry, playback, criteria))
        if not outcomes[-1].ok:
            break
    return outcomes


def play_chain(
    robot: RobotModel,
    column: ColumnGeometry,
    direction: str,
    tray_index: int,
    log_path: str | Path | None = None,
    directory: str | Path = library.DATA_DIR,
    config: ChainConfig | None = None,
    allow_unverified: bool = False,
) -> list[StageOutcome]:
    """Play the chained episode of ``direction`` through tray ``tray_index``'s manway.

    Stops at the first stage that fails (the runner then holds the robot); the outcomes of
    the stages played are returned.

    Raises:
        ValueError: ``direction`` is not ``down`` or ``up``, or the tray has none below.
        library.LibraryError: an entry is missing, corrupt or unverified (unless allowed).
    """
    config = config or ChainConfig()
    plan = plan_chain(
        robot, column, direction, tray_index, directory, allow_unverified, config.playback
    )
    first, last = plan.first, plan.last
    start_xy = approach_point(
        robot, column, plan.start_tray, first, config.approach, config.lateral
    )
    # sideways, to the side of the tray's centre: ahead is the column's wall (the arm
    # reaches 0.5 m), behind the stance the feet would meet the manway's buffer
    side = _heading(last)
    side = np.array([-side[1], side[0]])
    if side @ (np.asarray(column.center, dtype=float) - last[:2]) < 0.0:
        side = -side
    goal_out = last[:2] + config.walk_out * side

    outcomes: list[StageOutcome] = []
    log = McapLogger(log_path) if log_path is not None else None
    try:
        with MujocoBackend(column, robot) as backend:
            runner = Runner(backend, robot, log=log)
            q0 = robot.standing_configuration(
                x=float(start_xy[0]),
                y=float(start_xy[1]),
                yaw=yaw_from_xyzw(first[3:7]),
                ground_height=column.trays[plan.start_tray].height,
            )
            state = runner.adopt(backend.set_state(q0, np.zeros(robot.nv)))
            runner.event(state.time, "chain start", direction=direction, tray=tray_index)

            walk_in, state = _walk(
                runner, robot, column, plan.start_tray, first[:2], "walk in", config
            )
            refusal = plan.playbacks[0].start_refusal(state.q) if walk_in.ok else ""
            if refusal:
                walk_in = StageOutcome(
                    walk_in.name,
                    False,
                    walk_in.measured,
                    [refusal],
                    walk_in.start_time,
                    walk_in.end_time,
                )
            outcomes.append(walk_in)
            if not walk_in.ok:
                return outcomes
            motions = play_motions(runner, backend, robot, column, plan, config.criteria)
            outcomes.extend(motions)
            if len(motions) < 3 or not motions[-1].ok:
                return outcomes
            outcomes.append(
                _walk(runner, robot, column, plan.end_tray, goal_out, "walk out", config)[0]
            )
    finally:
        if log is not None:
            log.close()
    return outcomes


def approach_point(
    robot: RobotModel,
    column: ColumnGeometry,
    tray: int,
    first: np.ndarray,
    distance: float,
    lateral: float = 0.0,
) -> np.ndarray:
    """[m] (2,) a point ``distance`` behind the first knot ``first`` (nq,), or beside it or
    ahead of it (``lateral`` across), on tray ``tray``: the first well inside both barriers
    (h1, h2 >= 0.3) or else the one deepest inside them.

    Raises:
        ValueError: no candidate has h1, h2 >= 0.05.
    """
    barriers = LocomotionStack.create(column, robot, tray, 1e-3).walker.filter
    heading = _heading(first)
    left = np.array([-heading[1], heading[0]])
    best, best_h = None, -np.inf
    for direction in (-heading, left, -left, heading):
        across = np.array([-direction[1], direction[0]])
        point = first[:2] + distance * direction + lateral * across
        h1 = barriers.manway.value(point) if barriers.manway is not None else np.inf
        h2 = barriers.rim.value(point) if barriers.rim is not None else np.inf
        if min(h1, h2) >= APPROACH_BARRIER:
            return point
        if min(h1, h2) > best_h:
            best, best_h = point, min(h1, h2)
    if best is not None and best_h >= APPROACH_BARRIER_LEAST:
        return best
    raise ValueError(
        f"tray {tray}: no point {distance:.2f} m from the pre-motion's first knot "
        f"({first[0]:.3f}, {first[1]:.3f}) m lies inside the safe set"
    )


def _walk(
    runner: Runner,
    robot: RobotModel,
    column: ColumnGeometry,
    tray: int,
    goal: np.ndarray,
    label: str,
    config: ChainConfig,
) -> tuple[StageOutcome, RobotState]:
    """Walk tray ``tray`` to ``goal`` (2,) [m] and judge the arrival; also the last state."""
    assert runner.state is not None
    begin = runner.state.time
    stack = LocomotionStack.create(column, robot, tray, runner.backend.dt)
    result = runner.run(WalkTo(stack, goal, config.walk_budget, label))
    state = result.state
    distance = float(np.linalg.norm(state.q[:2] - goal))
    tilt = max(abs(a) for a in base_roll_pitch(state.q))
    measured = {"distance_to_goal": distance, "tilt": tilt}
    failures = [] if result.ok else [result.reason]
    if distance > config.arrival:
        failures.append(f"distance_to_goal: {distance:.3f} > {config.arrival:g}")
    if tilt > config.criteria.tilt:
        failures.append(f"tilt: {tilt:.3f} > {config.criteria.tilt:g}")
    return StageOutcome(label, not failures, measured, failures, begin, state.time), state
