"""``Hold``: hold a configuration under joint impedance, with the torques that carry it.

.. math::

    \\tau = \\tau_g(q_0) + K_p (q_0 - q) - K_d \\dot q,
    \\qquad \\tau_g = (g(q_0) - J_c^\\top f)_{\\text{act}},
    \\quad f = \\arg\\min \\|f\\|^2 \\ \\text{s.t.}\\ g_b(q_0) = J_{c,b}^\\top f

with f (12,) [N] the four foot forces and the subscript b the six floating-base rows. It
is the stand of a robot that has stopped, and what the runner falls back to when a
controller or behaviour fails: a robot halted halfway through the manway keeps its
posture instead of sagging into the hole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel
from player.behaviours.base import Behaviour, Status
from player.control.joint_gains import JointGains
from player.messages import MotorCommand, RobotState

HOLD_GAINS = JointGains(kp=80.0, kd=2.0, kp_linear=2000.0, kd_linear=50.0)


def static_gravity_torques(
    robot: RobotModel, q: np.ndarray, feet: tuple[str, ...] | None = None
) -> np.ndarray:
    """Motor torques (n_act,) [N m or N] that hold configuration q still on point feet.

    Args:
        robot: the robot model.
        q: configuration (nq,), pinocchio order.
        feet: the foot frames in contact (default: all four).
    """
    feet = robot.foot_frames if feet is None else feet
    data = robot.model.createData()
    gravity = pin.computeGeneralizedGravity(robot.model, data, q)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    J = np.vstack(
        [
            pin.getFrameJacobian(
                robot.model, data, robot.frame_id(f), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )[:3]
            for f in feet
        ]
    )
    forces = np.linalg.lstsq(J[:, :6].T, gravity[:6], rcond=None)[0]
    return (gravity - J.T @ forces)[robot.actuated_v_indices]


@dataclass(frozen=True, slots=True)
class HoldConfig:
    """Gains and length of a hold."""

    gains: JointGains = HOLD_GAINS
    duration: float = math.inf  # [s] done after this long (inf: until the runner stops)


class Hold(Behaviour):
    """Holds the actuated joints at ``q_ref`` (default: the configuration measured at start).

    Args:
        robot: the robot model.
        q_ref: (nq,) configuration to hold; None: the one measured when started.
        config: gains and duration.
    """

    name = "hold"

    def __init__(
        self, robot: RobotModel, q_ref: np.ndarray | None = None, config: HoldConfig = HoldConfig()
    ) -> None:
        super().__init__()
        self.robot, self.config = robot, config
        self.q_ref = None if q_ref is None else np.asarray(q_ref, dtype=float).copy()
        kp, kd = config.gains.vectors(robot)
        self.command = MotorCommand.zeros(kp.size)
        self.command.kp[:], self.command.kd[:] = kp, kd
        self._act_q = np.array([robot.joint_q_index(n) for n in robot.actuated_joint_names])

    def start(self, state: RobotState, dt: float) -> None:
        super().start(state, dt)
        q_ref = state.q.copy() if self.q_ref is None else self.q_ref
        self.command.q[:] = q_ref[self._act_q]
        self.command.dq[:] = 0.0
        self.command.tau[:] = static_gravity_torques(self.robot, q_ref)

    def tick(self, state: RobotState) -> MotorCommand | None:
        if state.time - self.start_time >= self.config.duration - 1e-9:
            self.finish(Status.DONE, "held for the set time")
            return None
        return self.command
