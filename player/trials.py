"""Simulation harnesses: a library transition played in MuJoCo and its outcome measured.

``play_transition`` places the robot at the trajectory's first knot (only a simulator can),
plays it with :class:`~player.behaviours.PlayTrajectory` through the runner, logs every
tick, and measures the outcome (the unscheduled contacts every tick, the support margin
and the feet's slip every 10 ms). A fault stops the playback; the runner then holds or
damps the joints as its rules say, and the log is finished either way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw
from player.backends import MujocoBackend
from player.behaviours import PlaybackConfig, PlayTrajectory
from player.behaviours.transition_outcome import TransitionOutcome
from player.logging import McapLogger
from player.messages import MotorCommand, RobotState
from player.playback_meter import PlaybackMeter
from player.runner import Runner


def play_transition(
    robot: RobotModel,
    column: ColumnGeometry,
    name: str | library.Trajectory,
    tray_index: int = 0,
    log_path: str | Path | None = None,
    directory: str | Path = library.DATA_DIR,
    turned: bool = False,
    config: PlaybackConfig | None = None,
    unverified: str = "",
    start_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> TransitionOutcome:
    """Play library trajectory ``name`` (or a loaded one) through ``tray_index``'s manway.

    Args:
        robot: the robot model.
        column: the column.
        name: the entry's name in ``directory``, or the trajectory itself.
        tray_index: the upper tray of the transition.
        log_path: MCAP log to write, if any.
        directory: the library.
        turned: play it in the manway frame turned by pi (the other long side).
        config: the playback's gains.
        unverified: why the entry is unverified, if it is (recorded in the log).
        start_offset: (forward [m], left [m], yaw [rad]) of the robot's placement from the
            first knot, in the frame of the motion's heading there: the whole robot moved
            and turned about the base's vertical, as a walked approach may leave it.

    Raises:
        library.LibraryError: the trajectory is missing, corrupt or made for another
            robot or column.
        ValueError: ``tray_index`` has no tray below it.
    """
    config = config or PlaybackConfig()
    if not 0 <= tray_index < column.n_trays - 1:
        raise ValueError(
            f"tray {tray_index}: a transition needs a tray below it (the column has trays "
            f"0..{column.n_trays - 1})"
        )
    trajectory = (
        library.load(name, column=column, directory=directory) if isinstance(name, str) else name
    )
    playback = PlayTrajectory(robot, column, trajectory, tray_index, config, turned=turned)
    log = McapLogger(log_path) if log_path is not None else None
    with MujocoBackend(column, robot) as backend:
        meter = PlaybackMeter(robot, column, playback, backend, start_time=0.0)

        def on_tick(state: RobotState, _command: MotorCommand) -> None:
            meter.on_tick(state)

        runner = Runner(backend, robot, log=log, on_tick=on_tick)
        try:
            q0, v0 = playback.initial_state()
            state = runner.adopt(backend.set_state(offset_configuration(q0, start_offset), v0))
            meter.restart(state.time)
            runner.event(state.time, "transition start", name=trajectory.name, tray=tray_index)
            if unverified:
                runner.event(state.time, "unverified entry used", text_detail=unverified)
            result = runner.run(playback)
            fault = "" if result.ok else result.reason  # a fault, or the behaviour failed
            runner.event(result.state.time, "transition end", fault=fault)
        finally:
            if log is not None:
                log.close()
    final = runner.state
    assert final is not None  # adopted above
    return meter.outcome(final, result)


def offset_configuration(q: np.ndarray, offset: tuple[float, float, float]) -> np.ndarray:
    """``q`` (nq,) with its base moved ``offset`` = (forward [m], left [m], yaw [rad]) in the
    frame of its heading and turned by the yaw about world z; joints unchanged."""
    forward, left, yaw = offset
    heading = yaw_from_xyzw(q[3:7])
    c, s = np.cos(heading), np.sin(heading)
    out = q.copy()
    out[0] += c * forward - s * left
    out[1] += s * forward + c * left
    turn = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw))
    out[3:7] = (turn * pin.Quaternion(q[3:7])).normalized().coeffs()
    return out
