"""Play one library transition in simulation: the robot placed at its first knot, the
paper's transition controller (:class:`player.transition_playback.TransitionPlayback`)
tracking it in MuJoCo, every tick logged, the outcome measured.

A fault (a non-finite state, a backend error) stops the playback and damps the joints
for a second; the log is flushed either way.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import library
from models.column import ColumnGeometry
from models.robot_description import FOOT_RADIUS
from models.robot_model import RobotModel, base_roll_pitch
from player.exceptions import PlayerError
from player.logging import McapLogger
from player.mujoco_backend import MujocoBackend
from player.transition_playback import TransitionPlayback

SETTLE = 1.0  # [s] the final knot held after the trajectory ends
DAMP_TIME = 1.0  # [s] joint damping after a fault


@dataclass(frozen=True, slots=True)
class TransitionOutcome:
    """What a played transition did.

    Attributes:
        final_q: (nq,) [m, -, rad] the state at the end, world frame.
        planned_final_q: (nq,) the trajectory's last knot, world frame.
        feet_heights: (4,) [m] world z of the foot spheres' lowest points at the end.
        max_torque_ratio: [-] largest |commanded tau| / tau_max before clipping.
        max_joint_error: [rad or m] largest |q_d - q| of an actuated joint.
        trunk_touched_plate: whether the trunk body ever touched a plate.
        fault: the error that stopped the playback, or ``""``.
    """

    final_q: np.ndarray
    planned_final_q: np.ndarray
    feet_heights: np.ndarray
    max_torque_ratio: float
    max_joint_error: float
    trunk_touched_plate: bool
    fault: str = ""

    @property
    def base_error(self) -> float:
        """[m] final base position's distance from the plan's."""
        return float(np.linalg.norm(self.final_q[:3] - self.planned_final_q[:3]))

    @property
    def roll_pitch(self) -> tuple[float, float]:
        """[rad] final base roll and pitch (world frame, pinocchio's roll-pitch-yaw)."""
        return base_roll_pitch(self.final_q)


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
    playback = TransitionPlayback(robot, column, trajectory, tray_index)
    backend = MujocoBackend(column, robot)
    state = backend.set_state(*playback.initial_state())
    touched, fault = False, ""
    steps = int(round((playback.duration + SETTLE) / backend.dt))
    log = McapLogger(log_path) if log_path is not None else None
    try:
        if log is not None:
            log.event(state.time, "transition start", name=name, tray=tray_index)
        for i in range(steps):
            try:
                tau = playback.command(state, i * backend.dt)
                state = backend.step(tau)
            except PlayerError as error:
                fault = str(error)
                if log is not None:
                    log.event(state.time, "fault", text_detail=fault)
                for _ in range(int(DAMP_TIME / backend.dt)):
                    state = backend.damp()
                break
            touched |= backend.body_touches_world("trunk")
            if log is not None:
                log.log_sample("/state", state.time, q=state.q, v=state.v, tau=tau)
        if log is not None:
            log.event(state.time, "transition end", fault=fault)
    finally:
        if log is not None:
            log.close()
        backend.close()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, state.q)
    feet = [data.oMf[robot.frame_id(f)].translation[2] - FOOT_RADIUS for f in robot.foot_frames]
    return TransitionOutcome(
        state.q.copy(),
        playback.trajectory.q[-1].copy(),
        np.array(feet),
        playback.max_torque_ratio,
        playback.max_joint_error,
        touched,
        fault,
    )
