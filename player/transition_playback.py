"""``TransitionPlayback``: a library trajectory played by the paper's transition controller.

.. math::

    \\tau = \\tau_{ff}(t) + K_p (q_d(t) - q) + K_d (\\dot q_d(t) - \\dot q)

on the actuated joints, clipped to the actuator limits, with :math:`q_d, \\dot q_d,
\\tau_{ff}` sampled from the trajectory (mapped from its manway frame to the world for the
tray it passes through). The feed-forward is the optimised torque: gravity compensation
alone cannot say how the load is shared between the feet and the wheel. Past the end the
final knot is held.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.control import JointGains, TransitionController
from player.messages import RobotState

# Stiff legs for the closed chains through the feet, softer arm, a stiff lead screw;
# tuned in MuJoCo on the committed down transition.
TRANSITION_GAINS = JointGains(
    kp=300.0, kd=5.0, kp_arm=150.0, kd_arm=3.0, kp_linear=5000.0, kd_linear=200.0
)


@dataclass(frozen=True, slots=True)
class PlaybackConfig:
    """Gains of the playback."""

    gains: JointGains = TRANSITION_GAINS


class TransitionPlayback:
    """Plays one library trajectory through the manway of tray ``tray_index``.

    Args:
        robot: the robot model.
        column: the column (the manway's pose in the world).
        trajectory: the trajectory as loaded (in its manway frame).
        tray_index: the upper tray of the transition.
        config: gains.

    Attributes:
        trajectory: the trajectory in the world frame.
        max_torque_ratio: [-] the largest |tau| / tau_max commanded before clipping.
        max_joint_error: [rad or m] the largest |q_d - q| seen on an actuated joint.
    """

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        trajectory: library.Trajectory,
        tray_index: int,
        config: PlaybackConfig = PlaybackConfig(),
    ) -> None:
        self.trajectory = library.trajectory_in_world(trajectory, column, tray_index)
        self.sampler = library.TrajectorySampler(self.trajectory)
        self.q_d, self.v_d, self.tau_ff = self.sampler.buffers()
        self.controller = TransitionController(robot, config.gains)
        self.max_torque_ratio = 0.0
        self.max_joint_error = 0.0

    @property
    def duration(self) -> float:
        """[s] length of the trajectory."""
        return self.trajectory.duration

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of the first knot, world frame, pinocchio conventions."""
        return self.trajectory.q[0].copy(), self.trajectory.v[0].copy()

    def command(self, state: RobotState, elapsed: float) -> np.ndarray:
        """Motor torques (n_act,) at ``elapsed`` [s] since the start; the buffer is reused."""
        t = min(self.trajectory.start_time + elapsed, self.trajectory.end_time)
        self.sampler.sample(t, self.q_d, self.v_d, self.tau_ff)
        controller = self.controller
        tau = controller.compute(state, self.q_d, self.v_d, self.tau_ff)
        self.max_torque_ratio = max(self.max_torque_ratio, controller.torque_ratio)
        act_q = controller.act_q
        self.max_joint_error = max(
            self.max_joint_error, float(np.max(np.abs(self.q_d[act_q] - state.q[act_q])))
        )
        return tau
