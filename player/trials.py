"""Simulation harnesses: a library transition played in MuJoCo and its outcome measured.

``play_transition`` places the robot at the trajectory's first knot (only a simulator can),
plays it with :class:`~player.behaviours.PlayTrajectory` through the runner, logs every
tick, and measures the outcome. A fault stops the playback; the runner then holds or
damps the joints as its rules say, and the log is finished either way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

import library
from models.column import ColumnGeometry
from models.robot_description import FOOT_RADIUS
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.behaviours import PlayTrajectory
from player.behaviours.transition_outcome import ContactMonitor, TransitionOutcome
from player.logging import McapLogger
from player.runner import Fault, Runner


def play_transition(
    robot: RobotModel,
    column: ColumnGeometry,
    name: str,
    tray_index: int = 0,
    log_path: str | Path | None = None,
    directory: str | Path = library.DATA_DIR,
) -> TransitionOutcome:
    """Play library trajectory ``name`` through the manway of ``tray_index`` in MuJoCo.

    Raises:
        library.LibraryError: the trajectory is missing, corrupt or made for another
            robot or column.
        ValueError: ``tray_index`` has no tray below it.
    """
    if not 0 <= tray_index < column.n_trays - 1:
        raise ValueError(
            f"tray {tray_index}: a transition needs a tray below it (the column has trays "
            f"0..{column.n_trays - 1})"
        )
    trajectory = library.load(name, column=column, directory=directory)
    playback = PlayTrajectory(robot, column, trajectory, tray_index)
    log = McapLogger(log_path) if log_path is not None else None
    with MujocoBackend(column, robot) as backend:
        monitor = ContactMonitor(
            playback.trajectory.schedule,
            backend.contact_geoms(),
            start_time=0.0,
            trajectory_start=playback.trajectory.start_time,
        )
        runner = Runner(
            backend,
            robot,
            log=log,
            on_tick=lambda state, _command: monitor.add(
                state.time, backend.geoms_touching_world(), backend.dt
            ),
        )
        try:
            state = runner.adopt(backend.set_state(*playback.initial_state()))
            monitor.start_time = state.time
            runner.event(state.time, "transition start", name=name, tray=tray_index)
            result = runner.run(playback)
            fault = "" if result.fault is Fault.NONE else result.reason
            runner.event(result.state.time, "transition end", fault=fault)
        finally:
            if log is not None:
                log.close()
    final = runner.state
    assert final is not None  # adopted above
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, final.q)
    feet = [data.oMf[robot.frame_id(f)].translation[2] - FOOT_RADIUS for f in robot.foot_frames]
    return TransitionOutcome(
        final_q=final.q.copy(),
        planned_final_q=playback.trajectory.q[-1].copy(),
        feet_heights=np.array(feet),
        max_torque_ratio=result.max_torque_ratio,
        time_over_torque_limit=result.time_over_torque_limit,
        max_joint_error=playback.max_joint_error,
        unscheduled_contacts=dict(monitor.unscheduled),
        fault=fault,
    )
