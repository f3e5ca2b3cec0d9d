"""``play_mission``: one mission in MuJoCo, from a validated mission file to its run folder.

It places the robot at the mission's start pose, clears every library entry the mission
will play (before the robot moves), runs :class:`~player.mission.driver.MissionDriver`,
and writes ``mission.mcap``, ``summary.json``, ``report.png`` and ``report.html`` into the
run folder. A disturbance (``push``) can be injected to test the halt path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw
from player.backends import Backend, MujocoBackend, MujocoBackendConfig
from player.backends.safety_layer import SafetyLayer
from player.backends.safety_limits import SafetyLimits
from player.estimation import EstimatedStateSource, StartPose
from player.logging import McapLogger
from player.messages import MotorCommand, RobotState
from player.mission.detection_pipeline import WorkerDetection
from player.mission.driver import MissionDriver, MissionResult
from player.mission.mission_file import Mission
from player.mission.recorder import MissionRecorder
from player.mission.summary import summary, write_summary
from player.runner import Runner

VIEW_PERIOD = 0.04  # [s] robot time between two Meshcat frames (25 Hz)


@dataclass(frozen=True, slots=True)
class Push:
    """A shove of the trunk during one library entry (testing the halt path).

    Attributes:
        entry: the entry's name (``down``); the push comes the first time it plays.
        time: [s] into that entry.
        force: [N] horizontal, along the robot's heading at the time.
        duration: [s] how long it lasts.
    """

    entry: str
    time: float
    force: float
    duration: float = 0.2

    @classmethod
    def parse(cls, text: str) -> Push:
        """``NAME:TIME:NEWTONS`` (e.g. ``down:3:400``).

        Raises:
            ValueError: the text is not of that form.
        """
        parts = text.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            return cls(parts[0], float(parts[1]), float(parts[2]))
        except ValueError:
            raise ValueError(
                f"--push {text!r}: expected NAME:TIME:NEWTONS, e.g. down:3:400"
            ) from None


@dataclass(frozen=True, slots=True)
class MissionOutcome:
    """What :func:`play_mission` produced."""

    result: MissionResult
    summary: dict
    out: Path


def play_mission(
    mission: Mission,
    column: ColumnGeometry,
    out: Path,
    directory: str | Path,
    seed: int = 0,
    allow_unverified: bool = False,
    view: bool = False,
    push: Push | None = None,
    on_progress: Callable[[str], None] | None = None,
    estimator: bool = False,
    robot_backend: Backend | None = None,
    truth: Callable[[], RobotState] | None = None,
) -> MissionOutcome:
    """Play ``mission`` in ``column`` (MuJoCo) and write the run folder ``out``.

    With ``estimator`` the backend withholds the ground truth and adds the IMU's noise
    (``MujocoBackendConfig.measured_only``), and the player runs on
    :class:`~player.estimation.EstimatedStateSource`, started at the mission's start pose;
    the safety figures are still judged on the simulator's truth.

    With ``robot_backend`` (an :class:`~player.backends.a1.A1Backend` with its depth camera)
    the mission is played on that robot instead: it must run on the ``estimator``, the
    robot stands where the mission's start pose says (nothing is placed), the safety
    layer's watchdog keeps the loop's deadline unless the robot is a lockstep emulator on
    loopback, and the safety figures are judged on ``truth`` (an emulator's simulator,
    in-process) or else on the estimate. Its library motions are judged on what the robot
    measures (:mod:`player.playback_meter`): the end contacts, base and tilt from the
    estimate, the torque demanded, the faults; the unscheduled contacts, the support
    margin and the slip are not measured there (each transition's record names them).

    Raises:
        library.LibraryError, HeadingError, ValueError: an entry is missing, corrupt,
            unverified (unless allowed) or does not fit, or a robot mission is asked
            without the estimator or its camera; raised before the robot moves.
    """
    if robot_backend is not None:
        if not estimator:
            raise ValueError("a mission on the robot runs on the estimator (--estimator)")
        if robot_backend.depth_camera is None:
            raise ValueError("a mission on the robot needs its depth camera")
    out.mkdir(parents=True, exist_ok=True)
    robot = RobotModel()
    first = mission.inspections[0].tray
    x, y, yaw = mission.start_pose or column.robot_start
    plate = column.trays[first].height
    source = EstimatedStateSource(robot, StartPose(x, y, yaw, plate)) if estimator else None
    say = on_progress or (lambda _line: None)
    with ExitStack() as stack:
        backend: Backend
        if robot_backend is None:
            config = MujocoBackendConfig(camera_seed=seed, measured_only=estimator, imu_seed=seed)
            sim = stack.enter_context(MujocoBackend(column, robot, config))
            backend, truth = sim, sim.true_state
        else:
            backend = stack.enter_context(robot_backend)
        log = stack.enter_context(McapLogger(out / "mission.mcap"))
        detection = stack.enter_context(WorkerDetection())
        # Every command passes the safety layer, as on the robot (its watchdog off where
        # the robot keeps no wall-clock deadline: a simulation, a lockstep emulator).
        runner: Runner

        def report(time: float, text: str, /, **fields: object) -> None:
            runner.event(time, text, **fields)

        keeps_time = robot_backend is not None and bool(getattr(robot_backend, "pace", False))
        limits = SafetyLimits() if keeps_time else SafetyLimits(deadline=math.inf)
        layer = SafetyLayer(backend, robot, limits, on_event=report)
        runner = Runner(layer, robot, source, log=log)
        q0 = robot.standing_configuration(x=x, y=y, yaw=yaw, ground_height=plate)
        if robot_backend is None:
            runner.adopt(layer.set_state(q0, np.zeros(robot.nv)))
        else:
            runner.reset()  # the robot stands where it stands: its first measurement
        driver = MissionDriver(
            mission,
            column,
            robot,
            backend,
            runner,
            directory,
            allow_unverified=allow_unverified,
            on_progress=say,
            seed=seed,
            detection=detection,
            truth=truth,
        )
        for entry in driver.result.entries:
            if not entry["verified"]:
                say(f"   UNVERIFIED (allowed by --allow-unverified): {entry['name']} at tray "
                    f"{entry['tray']}")  # fmt: skip
                runner.event(0.0, "unverified entry", **entry)
        driver.add_tick_hook(MissionRecorder(log, robot, column, driver).on_tick)
        if view:
            driver.add_tick_hook(_viewer_hook(column, robot, q0, say))
        if push is not None:
            if robot_backend is not None:
                raise ValueError("--push shoves a simulated robot only")
            driver.add_tick_hook(_push_hook(driver, sim, push))
        # Before the robot moves: the camera's GL context and the detector's worker start
        # (else the first image would stall a control tick for a quarter of a second).
        driver.camera.capture()
        detection.wait_ready()
        result = driver.run()
    data = summary(result, seed, mission.source, column.source)
    # min_h1, min_h2, the footholds and the fall: on the simulator's state, else the estimate
    data["safety_judged_on"] = "simulator" if truth is not None else "estimate"
    data["safety_layer"] = {  # what the layer between the player and the motors did
        "clamps": dict(layer.clamp_counts),
        "power_limited_ticks": layer.power_limited_ticks,
        "faults": {kind: n for kind, n in layer.faults.items() if n},
        "damping_latched": layer.damping_latched,
    }
    write_summary(data, out / "summary.json")
    try:
        from player.mission.report import write_report

        write_report(out, column)
    except Exception as error:  # noqa: BLE001 - a report must never lose the run
        say(f"   report not written: {type(error).__name__}: {error}")
    return MissionOutcome(result, data, out)


def _viewer_hook(
    column: ColumnGeometry, robot: RobotModel, q0: np.ndarray, say: Callable[[str], None]
) -> Callable[[RobotState, MotorCommand], None]:
    from models.meshcat_view import ColumnViewer

    viewer = ColumnViewer(column, robot)
    viewer.display(q0)
    viewer.frame_robot(q0)
    say(f"   Meshcat: open {viewer.url} (the camera follows the robot from tray to tray)")
    next_frame = [0.0]
    framed_z = [float(q0[2])]

    def hook(state: RobotState, _command: MotorCommand) -> None:
        if state.time >= next_frame[0]:
            next_frame[0] = state.time + VIEW_PERIOD
            viewer.display(state.q)
            if abs(state.q[2] - framed_z[0]) > 0.3:  # on another tray: follow it down or up
                framed_z[0] = float(state.q[2])
                viewer.frame_robot(state.q)

    return hook


def _push_hook(
    driver: MissionDriver, backend: MujocoBackend, push: Push
) -> Callable[[RobotState, MotorCommand], None]:
    window: list[float] = []  # [start, end] once the entry has begun

    def hook(state: RobotState, _command: MotorCommand) -> None:
        playback = driver.playback
        if not window and playback is not None and playback.name == push.entry:
            window.extend((state.time + push.time, state.time + push.time + push.duration))
        if window and window[0] <= state.time < window[1]:
            yaw = yaw_from_xyzw(state.q[3:7])
            backend.push(push.force * np.array([np.cos(yaw), np.sin(yaw), 0.0]))
        elif window and state.time >= window[1]:
            backend.push(np.zeros(3))

    return hook
