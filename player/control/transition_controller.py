"""``TransitionController``: the paper's simpler joint-space mode for library trajectories.

.. math::

    \\tau = \\mathrm{clip}\\big(\\tau_{ff} + K_p (q^d - q) + K_d (\\dot q^d - \\dot q),
    \\pm \\tau_{max}\\big)

on the actuated joints, sent as the motor command :math:`(q^d, \\dot q^d, K_p, K_d,
\\tau_{ff})` (the drivers apply the PD and the clip), with :math:`\\tau_{ff}` either a
given (optimised) feed-forward torque or gravity compensation at :math:`q^d`:
``FeedForward.GRAVITY`` is the paper's
:math:`\\tau_g = (g(q^d))_a`, the actuated rows of pinocchio's generalised gravity;
``FeedForward.STANCE_GRAVITY`` also lets the stance feet carry the body,
:math:`\\tau_g = (g - J_s^\\top f)_a` with :math:`f = \\arg\\min \\|f\\|^2` s.t.
:math:`g_b = J_{s,b}^\\top f` (the floating-base rows).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel
from player.control.exceptions import ControlError
from player.control.joint_gains import JointGains
from player.messages import MotorCommand, RobotState

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class FeedForward(enum.Enum):
    """Where the feed-forward torque comes from when none is given."""

    GRAVITY = "gravity"  # actuated rows of g(q^d), the paper's tau_g
    STANCE_GRAVITY = "stance_gravity"  # g(q^d) less what the stance feet carry


@dataclass
class TransitionController:
    """PD on (q^d, v^d) plus a feed-forward torque, clipped to the actuator limits.

    Args:
        robot: the robot model.
        gains: joint PD gains.
        feed_forward: gravity model used when :meth:`compute` gets no ``tau_ff``.
    """

    robot: RobotModel
    gains: JointGains = field(default_factory=lambda: JointGains(kp=80.0, kd=2.0))
    feed_forward: FeedForward = FeedForward.STANCE_GRAVITY

    def __post_init__(self) -> None:
        robot = self.robot
        self.data = robot.model.createData()
        self.act_v = np.asarray(robot.actuated_v_indices)
        self.act_q = np.array([robot.joint_q_index(n) for n in robot.actuated_joint_names])
        self.foot_ids = tuple(robot.frame_id(f) for f in robot.foot_frames)
        self.kp, self.kd = self.gains.vectors(robot)
        self.tau_max = robot.tau_max
        self.tau = np.zeros(self.act_v.size)
        self.tau_gravity = np.zeros(self.act_v.size)
        self._jacobian = np.zeros((3 * len(self.foot_ids), robot.nv))
        self._gravity = np.zeros(robot.nv)
        self._scratch = np.zeros(self.act_v.size)
        self.torque_ratio = 0.0  # [-] max |tau| / tau_max of the last command, before clipping
        self.command = MotorCommand.zeros(self.act_v.size)
        self.command.kp[:] = self.kp
        self.command.kd[:] = self.kd

    def gravity_torques(self, q: np.ndarray, stance: np.ndarray | None = None) -> np.ndarray:
        """Gravity feed-forward (n_act,) [N m or N] at q (nq,); the buffer is reused.

        Args:
            q: configuration (nq,).
            stance: (4,) bool feet in contact, for ``FeedForward.STANCE_GRAVITY`` (default all).
        """
        model, data = self.robot.model, self.data
        self._gravity[:] = pin.computeGeneralizedGravity(model, data, q)
        if self.feed_forward is FeedForward.STANCE_GRAVITY:
            stance = np.ones(len(self.foot_ids), dtype=bool) if stance is None else stance
            if not np.any(stance):
                raise ControlError("stance gravity compensation needs at least one stance foot")
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            jacobian = self._jacobian
            jacobian[:] = 0.0
            for i, frame in enumerate(self.foot_ids):
                if stance[i]:
                    jacobian[3 * i : 3 * i + 3] = pin.getFrameJacobian(model, data, frame, _LWA)[:3]
            forces = np.linalg.lstsq(jacobian[:, :6].T, self._gravity[:6], rcond=None)[0]
            self._gravity -= jacobian.T @ forces
        np.take(self._gravity, self.act_v, out=self.tau_gravity)
        return self.tau_gravity

    def compute(
        self,
        state: RobotState,
        q_desired: np.ndarray,
        v_desired: np.ndarray,
        tau_ff: np.ndarray | None = None,
        stance: np.ndarray | None = None,
    ) -> MotorCommand:
        """The motor command; the returned object is reused.

        ``tau`` holds the torque it demands at the measured state and ``torque_ratio`` its
        largest ratio to the limit, both before the drivers' clip.

        Args:
            state: measured state.
            q_desired: (nq,) desired configuration (only its actuated joints are tracked).
            v_desired: (nv,) desired velocity (likewise).
            tau_ff: (n_act,) [N m or N] feed-forward torque; None for gravity compensation.
            stance: (4,) bool feet in contact, for ``FeedForward.STANCE_GRAVITY``.
        """
        command = self.command
        command.q[:] = q_desired[self.act_q]
        command.dq[:] = v_desired[self.act_v]
        command.tau[:] = self.gravity_torques(q_desired, stance) if tau_ff is None else tau_ff
        tau, scratch = self.tau, self._scratch
        np.subtract(command.q, state.q[self.act_q], out=tau)
        tau *= self.kp
        np.subtract(command.dq, state.v[self.act_v], out=scratch)
        scratch *= self.kd
        tau += scratch
        tau += command.tau
        np.abs(tau, out=scratch)
        scratch /= self.tau_max
        self.torque_ratio = float(scratch.max())
        return command
