"""``MissionDriver``: the state machine of :mod:`player.mission.states`, run on one runner.

Each state runs behaviours on the one :class:`~player.runner.Runner` (walks, the search,
the library playbacks) and changes state only on what they measured: arrival, perception,
each playback's verdict (judged as ``verify`` judges it), a refused start. Every state has
a time budget, handed to its behaviours; a behaviour that fails, runs out of budget, or a
fall detected from the measured state ends in Halt, which holds the last measured
configuration under joint impedance (or damps the joints after a sensor fault or a fall)
and names the state and the reason.

Alongside, every tick, the driver measures what a safety claim is judged by: h1 and h2 of
the paper's barriers on the column's true geometry at the measured base while the filter
is on, every landed foothold against the manway's box (plus its buffer) and the rim, a
fall, and the tick's wall time.
"""

from __future__ import annotations

import math
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from models.column import ColumnGeometry
from models.robot_model import RobotModel, base_roll_pitch
from models.rotations import yaw_from_xyzw
from player.backends import Backend, MujocoBackend
from player.backends.camera import DepthCamera
from player.behaviours import Hold, HoldConfig, PlayTrajectory, SearchManway, Status
from player.behaviours.walk_to import WalkTo
from player.chain import ChainPlan, StageOutcome, approach_point, plan_chain, play_entry
from player.estimation import EstimatedStateSource, rigid_fit_2d
from player.exceptions import FallError
from player.gait import FootstepPlannerConfig
from player.locomotion import LocomotionStack
from player.locomotion.path_planner import PathError, plan_path
from player.messages import MotorCommand, RobotState
from player.mission.detection_pipeline import DetectionPipeline, InlineDetection
from player.mission.manway_search import ManwaySearch
from player.mission.mission_file import Mission, work_frame_to_world
from player.mission.poses import back_off, search_pose
from player.mission.states import MissionState, check_change
from player.runner import Fault, Runner, RunResult
from player.safety import barriers_of_tray
from player.verification.criteria import VerifyCriteria

S = MissionState
FOOTHOLD_BUFFER = FootstepPlannerConfig().manway_buffer  # [m] the manway box's buffer
ALIGNED = (0.03, math.radians(3.0))  # [m, rad] a pose this close needs no walk to it


@dataclass
class Visit:
    """One stay in one state.

    Attributes:
        state: the state.
        tray: the tray the robot stood on when it began.
        start: [s] sim time it began; end: [s] ... ended.
        figure: the measured figure that ended it (or the failure).
    """

    state: MissionState
    tray: int
    start: float
    end: float = math.nan
    figure: str = ""


@dataclass
class MissionResult:
    """What the mission did, measured (see :func:`player.mission.summary.summary`)."""

    success: bool = False
    halted: dict | None = None
    visits: list[Visit] = field(default_factory=list)
    trays_inspected: list[int] = field(default_factory=list)
    waypoints: list[dict] = field(default_factory=list)
    transitions: list[dict] = field(default_factory=list)
    min_h1: float = math.inf
    min_h2: float = math.inf
    unsafe_footholds: int = 0
    landed_footholds: int = 0
    fell: bool = False
    damped: bool = False
    tick_times: array = field(default_factory=lambda: array("d"))
    sim_time: float = 0.0
    wall_time: float = 0.0
    entries: list[dict] = field(default_factory=list)
    estimation: list[dict] = field(default_factory=list)  # the estimate's errors, measured
    max_estimate_error: float = 0.0  # [m] largest base position error (horizontal)


class HaltError(Exception):
    """Raised inside the driver to go to Halt; the message is the reason."""

    def __init__(self, reason: str, damped: bool = False) -> None:
        super().__init__(reason)
        self.damped = damped


class MissionDriver:
    """Runs ``mission`` in ``column`` on ``backend`` (simulation).

    Args:
        mission: the validated mission.
        column: its column.
        robot: the robot model.
        backend: the simulator, reset, with a depth camera.
        runner: the one runner (already adopted at the start pose).
        directory: the trajectory library.
        allow_unverified: play entries without a passing verdict (logged).
        on_progress: called with one line per state change.
        seed: seed of the perception's random draws.
        detection: where the manway detector runs (default: inline, in this process).
    """

    def __init__(
        self,
        mission: Mission,
        column: ColumnGeometry,
        robot: RobotModel,
        backend: Backend,
        runner: Runner,
        directory: str | Path,
        allow_unverified: bool = False,
        on_progress: Callable[[str], None] | None = None,
        seed: int = 0,
        detection: DetectionPipeline | None = None,
        truth: Callable[[], RobotState] | None = None,
    ) -> None:
        self.seed = seed
        # what judges the safety figures when the player runs on the estimate: the
        # simulator's state (None on a robot: judged on the estimate itself)
        self.truth = truth if truth is not None else getattr(backend, "true_state", None)
        self.detection = detection or InlineDetection()
        self._plate_heights = np.array([tray.height for tray in column.trays])  # [m]
        self._plan_data = robot.model.createData()  # the planned feet, for the estimator
        self._foot_ids = [robot.frame_id(f) for f in robot.foot_frames]
        source = runner.source
        self.estimator = source if isinstance(source, EstimatedStateSource) else None
        self.mission, self.column, self.robot = mission, column, robot
        self.backend, self.runner = backend, runner
        self.parameters = mission.parameters
        self.criteria = VerifyCriteria()
        self.on_progress = on_progress or (lambda _line: None)
        self.result = MissionResult()
        self._wall_start = time.perf_counter()
        camera = backend.depth_camera
        if camera is None:
            raise ValueError("the mission needs a backend with a depth camera")
        self.camera: DepthCamera = camera
        # every crossing cleared before the robot moves (refusals name entry and tray)
        self.plans: list[ChainPlan] = [
            plan_chain(robot, column, direction, tray, directory, allow_unverified)
            for direction, tray in mission.crossings()
        ]
        for plan in self.plans:
            for entry in plan.entries:
                self.result.entries.append(
                    {
                        "name": entry.trajectory.name,
                        "tray": entry.tray,
                        "turned": entry.turned,
                        "verified": entry.verified,
                        "file_hash": entry.file_hash,
                        "controller_hash": entry.controller_hash,
                        "unverified_reason": entry.reason,
                    }
                )
        self.state = S.START
        self.index = 0  # position in mission.inspections
        self.stack: LocomotionStack | None = None
        self.walking = False  # a walk behaviour runs
        self.current_walk: WalkTo | None = None  # the latest walk (its footholds)
        self.playback: PlayTrajectory | None = None
        self._barriers = barriers_of_tray(column, mission.trays[0])
        self._plate = column.trays[mission.trays[0]].height
        self._ticks = 0
        self._hooks: list[Callable[[RobotState, MotorCommand], None]] = []
        self._halting = False
        self._fall = ""
        runner.on_tick = self._on_tick

    def add_tick_hook(self, hook: Callable[[RobotState, MotorCommand], None]) -> None:
        """Call ``hook(state, command)`` after every tick (a viewer, a disturbance)."""
        self._hooks.append(hook)

    # ------------------------------------------------------------------ measurement
    @property
    def tray(self) -> int:
        """The tray the robot stands on."""
        return self.mission.inspections[self.index].tray

    def _on_tick(self, state: RobotState, command: MotorCommand) -> None:
        for hook in self._hooks:
            hook(state, command)
        if self._halting:
            return
        result = self.result
        result.tick_times.append(self.runner.last_tick_time)
        self._ticks += 1
        q = state.q
        estimator = self.estimator
        if estimator is not None:  # the contacts it is told; safety judged on the truth
            self._plan_contacts(estimator)
            if self.truth is not None:
                q = self.truth().q
                error = math.hypot(q[0] - state.q[0], q[1] - state.q[1])
                if error > result.max_estimate_error:
                    result.max_estimate_error = error
        if self.walking and self.stack is not None:
            manway_on, rim_on = self.stack.walker.filter.enabled
            manway, rim = self._barriers
            if manway_on:
                h1 = manway.value(q[:2])
                if h1 < result.min_h1:
                    result.min_h1 = h1
            if rim_on:
                h2 = rim.value(q[:2])
                if h2 < result.min_h2:
                    result.min_h2 = h2
        if self._ticks % 10:
            return
        p = self.parameters
        playback = self.playback
        roll, pitch = base_roll_pitch(q)
        if playback is not None and playback.status is Status.RUNNING:
            planned = base_roll_pitch(playback.q_d)
            tilt = max(abs(roll - planned[0]), abs(pitch - planned[1]))
            drop = float(playback.q_d[2] - q[2])
        else:
            tilt, drop = max(abs(roll), abs(pitch)), self._plate + p.fall_height - float(q[2])
        if tilt > p.fall_tilt or drop > (0.15 if playback is not None else 0.0):
            result.fell = True
            self._fall = (
                f"fall detected at t = {state.time:.2f} s: tilt {tilt:.2f} rad"
                f" (bound {p.fall_tilt:g}), base z {q[2]:.3f} m"
            )
            raise FallError(self._fall)

    def _plan_contacts(self, estimator: EstimatedStateSource) -> None:
        """Tell the estimator what the running behaviour schedules: the entry's contacts
        during a playback, else the gait's stance on this tray's plate."""
        plan, playback = estimator.plan, self.playback
        if playback is not None and playback.status is Status.RUNNING:
            playback.scheduled_feet(plan.stance)
            # each foot on the plate nearest to where the entry plans it (the plates'
            # heights are the column's)
            pin.framesForwardKinematics(self.robot.model, self._plan_data, playback.q_d)
            frames = self._plan_data.oMf
            feet_z = np.array([frames[i].translation[2] for i in self._foot_ids])
            nearest = np.abs(feet_z[:, None] - self._plate_heights[None, :]).argmin(axis=1)
            plan.plate_height = self._plate_heights[nearest]
        elif self.stack is not None:
            np.copyto(plan.stance, self.stack.walker.stance)
            plan.plate_height = self.stack.walker.plate_height

    def _anchor(self, tray: int, measured: np.ndarray, now: float) -> np.ndarray:
        """Re-anchor the estimate on a manway measurement (estimator runs only).

        The manway measured from the believed pose is where the column file has it, moved
        by the estimate's error; the rigid motion of the plane that maps the measured
        corners onto the file's is applied to the estimate, and the walk restarts from
        the corrected state. Returns the corners in the corrected frame (4, 2) [m].
        """
        assert self.estimator is not None and self.stack is not None
        self._record_estimate("before manway fix")
        expected = self.column.manway_vertices_in_world(tray)
        yaw, pivot, shift, order = rigid_fit_2d(measured, expected)
        self.estimator.correct(yaw, pivot, shift)
        state = self.estimator.restate()
        self.runner.state = state
        self.stack.start(state)
        self._record_estimate("after manway fix")
        errors = {}  # against the truth, where there is one
        if self.truth is not None:
            fixed = self.result.estimation[-1]
            errors = {"position_error": fixed["position_error"], "yaw_error": fixed["yaw_error"]}
        self.runner.event(
            now, "estimate anchored", tray=tray, yaw=yaw, shift=np.asarray(shift), **errors
        )
        c, s = math.cos(yaw), math.sin(yaw)
        return (measured[order] - pivot) @ np.array([[c, s], [-s, c]]) + pivot + shift

    def _record_estimate(self, label: str) -> None:
        """The estimate's error against the simulator's truth now (estimator runs only)."""
        if self.estimator is None or self.runner.state is None or self.truth is None:
            return
        belief, truth = self.runner.state.q, self.truth().q
        self.result.estimation.append(
            {
                "label": label,
                "tray": self.tray,
                "time": self._now(),
                "position_error": float(np.hypot(*(belief[:2] - truth[:2]))),
                "height_error": float(belief[2] - truth[2]),
                "yaw_error": abs(
                    math.remainder(yaw_from_xyzw(belief[3:7]) - yaw_from_xyzw(truth[3:7]), math.tau)
                ),
            }
        )

    def _run(self, behaviour) -> RunResult:  # noqa: ANN001 - any Behaviour
        result = self.runner.run(behaviour)
        if result.fault is Fault.SENSOR:
            raise HaltError(result.reason, damped=True)
        if not result.ok:
            raise HaltError(result.reason)
        return result

    def _now(self) -> float:
        assert self.runner.state is not None
        return self.runner.state.time

    # ---------------------------------------------------------------------- walking
    def _new_tray(self) -> None:
        tray = self.tray
        self.stack = LocomotionStack.create(self.column, self.robot, tray, self.backend.dt)
        self._barriers = barriers_of_tray(self.column, tray)
        self._plate = self.column.trays[tray].height
        self._filter(True)  # a new tray's walker starts with both barriers on

    def _filter(self, on: bool) -> None:
        """Switch both CBFs on or off (logged: the report shades the lifted spans)."""
        assert self.stack is not None
        self.stack.walker.filter.enable(on, on)
        self.runner.event(self._now(), "filter", manway=on, rim=on, tray=self.tray)

    def _walk(self, goal: np.ndarray, label: str, budget: float, yaw: float | None = None):
        """Walk to ``goal`` [m] (2,) (turning to ``yaw`` [rad]); returns the distance [m]
        of the measured base from the goal and the heading error [rad] at arrival."""
        assert self.stack is not None
        barriers = self.stack.walker.filter
        legs = [goal]
        if all(barriers.enabled):  # round the ellipse, never into the filter's deadlock
            try:
                assert self.runner.state is not None
                here = self.stack.walker.phi if self.stack.started else self.runner.state.q[:2]
                legs = plan_path(here, goal, barriers.manway, barriers.rim)
            except PathError as error:
                raise HaltError(f"{label}: {error}") from None
        end = self._now() + budget
        for k, leg in enumerate(legs):
            last = k == len(legs) - 1
            name = label if last else f"{label} (via {k + 1} of {len(legs) - 1})"
            walk = WalkTo(self.stack, leg, end - self._now(), name, yaw=yaw if last else None)
            self.current_walk = walk
            self.walking = True
            try:
                result = self._run(walk)
            finally:
                self.walking = False
                self._count_footholds(walk)
        self._record_estimate(label)
        q = result.state.q
        distance = float(np.hypot(*(q[:2] - goal)))
        heading = 0.0 if yaw is None else abs(math.remainder(yaw_from_xyzw(q[3:7]) - yaw, math.tau))
        return distance, heading

    def _count_footholds(self, walk: WalkTo) -> None:
        tray, column = self.tray, self.column
        for _leg, xy in walk.landed:
            self.result.landed_footholds += 1
            inside_buffer = column.distance_outside_manway(tray, xy[:2]) < FOOTHOLD_BUFFER
            outside = float(np.hypot(*(xy[:2] - np.asarray(column.center)))) > column.tray_radius
            if inside_buffer or outside:
                self.result.unsafe_footholds += 1

    # ----------------------------------------------------------------------- states
    def run(self) -> MissionResult:
        """Play the mission to Complete or Halt."""
        self._new_tray()
        self._change(S.SEARCHING, f"{len(self.plans)} crossings cleared")
        at_manway = False  # the next search is the one at the manway
        ready_next = False  # the manway waypoint is reached: the ready spot is next
        searched = False  # this crossing's search at the manway is done
        retries = 0
        try:
            while self.state not in (S.COMPLETE, S.HALT):
                if self.state is S.SEARCHING:
                    figure = self._searching(at_manway)
                    self._change(S.GO_TO_MANWAY if at_manway else S.INSPECTION, figure)
                elif self.state is S.INSPECTION:
                    figure = self._inspection()
                    last = self.index == len(self.mission.inspections) - 1
                    self._change(S.GO_TO_SAFE if last else S.GO_TO_MANWAY, figure)
                elif self.state is S.GO_TO_MANWAY:
                    plan = self.plans[self.index]
                    if not ready_next:
                        figure = self._to_manway_waypoint(plan)
                        ready_next = True
                        # the hole is in this plate: look again, once (not on a re-approach)
                        if plan.direction == "down" and not searched:
                            at_manway = searched = True
                            self._change(S.SEARCHING, figure)
                            continue
                    refusal, figure = self._to_ready_spot(plan)
                    if refusal:
                        retries += 1
                        if retries > self.parameters.start_retries:
                            raise HaltError(f"{refusal} ({retries - 1} re-approaches)")
                        ready_next = False
                        self._change(S.GO_TO_MANWAY, f"start refused ({retries}): {refusal}")
                        continue
                    self._change(S.PRE_MOTION, figure)
                elif self.state in (S.PRE_MOTION, S.TRANSITION, S.POST_MOTION):
                    order = (S.PRE_MOTION, S.TRANSITION, S.POST_MOTION)
                    stage = order.index(self.state)
                    figure = self._play(self.plans[self.index], stage)
                    if self.state is S.POST_MOTION:
                        self.index += 1
                        at_manway = ready_next = searched = False
                        retries = 0
                        self._new_tray()
                        self._change(S.SEARCHING, figure)
                    else:
                        self._change(order[stage + 1], figure)
                elif self.state is S.GO_TO_SAFE:
                    self._change(S.COMPLETE, self._to_safe())
        except HaltError as halt:
            self._halt(str(halt), halt.damped)
        except KeyboardInterrupt:  # the operator's stop: damp, keep the record
            self._halt("operator stop (interrupt)", damped=True)
        result = self.result
        result.success = self.state is S.COMPLETE
        result.sim_time = self._now()
        result.wall_time = time.perf_counter() - self._wall_start
        return result

    def _budget_left(self) -> float:
        """[s] what is left of the current state's budget."""
        return self._deadline - self._now()

    def _change(self, after: MissionState, figure: str) -> None:
        before = self.state
        check_change(before, after)
        now = self._now()
        visits = self.result.visits
        if visits:
            visits[-1].end, visits[-1].figure = now, figure
        visits.append(Visit(after, self.tray, now))
        self.state = after
        self._deadline = now + self._state_budget(after)
        wall = time.perf_counter() - self._wall_start
        self.runner.event(
            now, "state", state=after.value, previous=before.value, tray=self.tray, figure=figure
        )
        self.on_progress(
            f"{now:7.1f} s sim {wall:7.1f} s wall  tray {self.tray}  "
            f"{before.value} -> {after.value}: {figure}"
        )

    def _state_budget(self, state: MissionState) -> float:
        p = self.parameters
        inspection = self.mission.inspections[self.index]
        if state is S.SEARCHING:
            return p.turn_time + p.search_time
        if state is S.INSPECTION:
            return p.time_per_waypoint * max(len(inspection.waypoints), 1)
        if state in (S.GO_TO_MANWAY, S.GO_TO_SAFE):
            return p.turn_time + p.time_per_waypoint
        if state in (S.PRE_MOTION, S.TRANSITION, S.POST_MOTION):
            stage = (S.PRE_MOTION, S.TRANSITION, S.POST_MOTION).index(state)
            playback = self.plans[self.index].playbacks[stage]
            return playback.duration + playback.config.settle + p.playback_margin
        return math.inf

    def _searching(self, at_manway: bool) -> str:
        assert self.stack is not None and self.runner.state is not None
        tray, column, p = self.tray, self.column, self.parameters
        if not at_manway:  # a new tray: face where the column says the manway is
            try:
                pose, yaw = search_pose(column, tray, p.search_distance, self.stack.walker.filter)
            except ValueError as error:
                raise HaltError(str(error)) from None
            q = self.runner.state.q
            far = float(np.hypot(*(q[:2] - pose))) > ALIGNED[0]
            if far or abs(math.remainder(yaw_from_xyzw(q[3:7]) - yaw, math.tau)) > ALIGNED[1]:
                self._walk(pose, "search pose", self._budget_left(), yaw=yaw)
        search = SearchManway(
            self.stack,
            ManwaySearch(
                self.robot,
                column,
                tray,
                self.camera.intrinsics,
                seed=self.seed,
                pipeline=self.detection,
            ),
            self.camera,
            time_budget=min(p.search_time, self._budget_left()),
        )
        result = self._run(search)
        estimate = search.result
        assert estimate is not None
        truth = column.manway_vertices_in_world(tray)
        gaps = np.linalg.norm(truth[:, None, :] - estimate.vertices_in_world[None, :, :2], axis=2)
        corner_error = float(gaps.min(axis=1).max())
        vertices = estimate.vertices_in_world[:, :2]
        if self.estimator is not None:
            vertices = self._anchor(tray, vertices, result.state.time)
        self.stack.walker.filter.set_manway_vertices(vertices)
        self.runner.event(
            result.state.time,
            "manway found",
            tray=tray,
            vertices=estimate.vertices_in_world.ravel(),
            images=search.search.images,
            length=estimate.length,
            width=estimate.width,
            corner_error=corner_error,
        )
        return (
            f"manway found after {search.search.images} images, {estimate.length:.3f} x "
            f"{estimate.width:.3f} m, corners within {1000 * corner_error:.1f} mm of the true ones"
        )

    def _inspection(self) -> str:
        inspection = self.mission.inspections[self.index]
        worst = 0.0
        for k, local in enumerate(inspection.waypoints):
            goal = work_frame_to_world(self.column, self.tray, local)
            label = f"waypoint {k + 1}"
            distance, _ = self._walk(goal, label, self._budget_left())
            worst = max(worst, distance)
            self._record_waypoint(label, goal, distance)
        self.result.trays_inspected.append(self.tray)
        return f"{len(inspection.waypoints)} waypoints, each within {100 * worst:.1f} cm"

    def _record_waypoint(self, label: str, goal: np.ndarray, distance: float, **extra) -> None:
        record = {"tray": self.tray, "name": label, "goal": goal.tolist(), "distance": distance}
        record.update(extra)
        self.result.waypoints.append(record)
        self.runner.event(self._now(), "reached", **record)

    def _to_manway_waypoint(self, plan: ChainPlan) -> str:
        first = plan.first
        yaw = yaw_from_xyzw(first[3:7])
        assert self.stack is not None
        goal = self._manway_waypoint(first, yaw)
        self._filter(True)
        distance, heading = self._walk(goal, "manway waypoint", self._budget_left(), yaw=yaw)
        self._record_waypoint("manway waypoint", goal, distance, heading=heading)
        return f"manway waypoint within {100 * distance:.1f} cm, {math.degrees(heading):.1f} deg"

    def _manway_waypoint(self, first: np.ndarray, yaw: float) -> np.ndarray:
        """[m] (2,) the go-to-manway waypoint: ``approach_distance`` straight behind the
        ready spot (facing the manway, so the camera sees it), or nearer if that is outside
        the filter's safe set; else beside the spot (:func:`approach_point`)."""
        assert self.stack is not None
        back = -np.array([math.cos(yaw), math.sin(yaw)])
        distance = self.parameters.approach_distance
        point = back_off(self.stack.walker.filter, first[:2], back, distance)
        if point is not None:
            return point
        return approach_point(self.robot, self.column, self.tray, first, distance)

    def _to_ready_spot(self, plan: ChainPlan) -> tuple[str, str]:
        """Walk to the transition-ready spot with both CBFs lifted (footstep replanning
        still keeps the feet out of the manway's box); the playback's start refusal."""
        first = plan.first
        yaw = yaw_from_xyzw(first[3:7])
        assert self.stack is not None
        self._filter(False)
        distance, heading = self._walk(first[:2], "ready spot", self._budget_left(), yaw=yaw)
        self._record_waypoint("transition-ready spot", first[:2], distance, heading=heading)
        assert self.runner.state is not None
        refusal = plan.playbacks[0].start_refusal(self.runner.state.q)
        p = self.parameters
        if not refusal and (distance > p.ready_tolerance or heading > p.ready_heading_tolerance):
            refusal = (
                f"ready spot: the base stands {100 * distance:.1f} cm and "
                f"{math.degrees(heading):.1f} deg from the first knot, beyond the mission's "
                f"ready tolerance ({100 * p.ready_tolerance:.1f} cm, "
                f"{math.degrees(p.ready_heading_tolerance):.1f} deg): re-approach"
            )
        figure = f"ready spot within {100 * distance:.1f} cm, {math.degrees(heading):.1f} deg"
        return refusal, figure

    def _play(self, plan: ChainPlan, stage: int) -> str:
        entry, playback = plan.entries[stage], plan.playbacks[stage]
        self.playback = playback
        try:
            outcome: StageOutcome = play_entry(
                self.runner, self.backend, self.robot, self.column, entry, playback, self.criteria
            )
        finally:
            self.playback = None
        self._record_estimate(f"after {outcome.name}")
        measured = outcome.measured
        self.result.transitions.append(
            {
                "name": outcome.name,
                "tray": plan.tray,
                "turned": entry.turned,
                "success": outcome.ok,
                "measured": measured,  # NaN (null in the summary): not measured, on a robot
                "not_measured": sorted(k for k, v in measured.items() if math.isnan(v)),
                "contacts_sensed": isinstance(self.backend, MujocoBackend),
                "failures": outcome.failures,
                "start": outcome.start_time,
                "end": outcome.end_time,
            }
        )
        if self.result.fell:
            raise HaltError(f"{outcome.name}: {self._fall}", damped=True)
        if not outcome.ok:
            raise HaltError(f"{outcome.name} failed: " + "; ".join(outcome.failures))
        figures = ", ".join(
            f"{k} {v:.3g}"
            for k, v in outcome.measured.items()
            if k in ("base_from_plan", "tilt", "contact_on_plate")
        )
        return f"{outcome.name} passed ({figures})"

    def _to_safe(self) -> str:
        goal = work_frame_to_world(self.column, self.tray, self.mission.safe_location)
        distance, _ = self._walk(goal, "safe location", self._budget_left())
        self._record_waypoint("safe location", goal, distance)
        return f"safe location within {100 * distance:.1f} cm"

    def _halt(self, reason: str, damped: bool) -> None:
        state = self.state
        now = self._now()
        self.result.halted = {"state": state.value, "reason": reason, "time": now}
        self.result.damped = damped
        action = "damping the joints" if damped else "holding the last measured posture"
        self._change(S.HALT, f"{reason}; {action}")
        self._halting = True
        assert self.runner.state is not None
        if damped:
            self.runner.damp()  # the state cannot be trusted: no model-based command
        else:
            q = self.runner.state.q.copy()
            hold = Hold(self.robot, q, HoldConfig(duration=self.parameters.halt_time))
            hold_result = self.runner.run(hold)
            if hold_result.fault is Fault.SENSOR:
                self.result.damped = True
        self.result.visits[-1].end = self._now()
        self.result.visits[-1].figure = reason
