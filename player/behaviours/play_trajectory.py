"""``PlayTrajectory``: a library trajectory played by the paper's transition controller.

.. math::

    \\tau = \\tau_{ff}(t) + K_p (q_d(t) - q) + K_d (\\dot q_d(t) - \\dot q)

on the actuated joints (sent as a motor command: the drivers apply the PD and clip to the
actuator limits), with :math:`q_d, \\dot q_d, \\tau_{ff}` sampled from the trajectory
mapped from its manway frame to the world for the tray it passes through. The
feed-forward is the optimised torque: gravity compensation alone cannot say how the load is
shared between the feet and the wheel. The stance legs' references are rewritten by
:class:`~player.control.stance_retarget.StanceRetarget` so that the base follows its
planned pose in the world over the feet where they stand (and roll): that takes out the
start offset a walked approach leaves, a foot landed off its plan, and the feet's rolling
(joint tracking alone carried *up*'s base 4 cm off and its boom onto the plate). A start
farther from the first knot than :class:`StartTolerance` is refused: the behaviour fails
at once, naming the offset, and the robot is held where it stands. After the end the
final knot is held for ``settle`` seconds; then the behaviour is done.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw
from player.behaviours.base import Behaviour, Status
from player.control import JointGains, TransitionController
from player.control.stance_retarget import RetargetConfig, StanceRetarget
from player.messages import MotorCommand, RobotState

# Stiff legs for the closed chains through the feet, softer arm, a stiff lead screw;
# tuned in MuJoCo on the committed down transition.
TRANSITION_GAINS = JointGains(
    kp=300.0, kd=5.0, kp_arm=150.0, kd_arm=3.0, kp_linear=5000.0, kd_linear=200.0
)


@dataclass(frozen=True, slots=True)
class StartTolerance:
    """How far from its first knot a trajectory may start (the retargeting takes it out).

    ``verify`` and the slow start-offset test prove every start within 2 cm in x and y and
    5 deg in yaw; the bounds leave a margin over that and cover what the approach leaves
    (the walker arrives within 1 cm and 2 deg). Beyond them the playback refuses to start,
    and the mission re-approaches.

    Attributes:
        position: [m] largest horizontal distance of the base from the first knot's.
        yaw: [rad] largest heading difference.
        height: [m] largest vertical difference (the robot must stand on the right plate).
    """

    position: float = 0.03
    yaw: float = float(np.deg2rad(7.0))
    height: float = 0.03


@dataclass(frozen=True, slots=True)
class PlaybackConfig:
    """Gains of the playback, its stance-leg retargeting and the hold after it.

    ``retarget`` None plays the joints as planned (no correction of the base's offset).
    """

    gains: JointGains = TRANSITION_GAINS
    settle: float = 1.0  # [s] the final knot held after the trajectory ends
    retarget: RetargetConfig | None = RetargetConfig()
    start_tolerance: StartTolerance = StartTolerance()


class PlayTrajectory(Behaviour):
    """Plays one library trajectory through the manway of tray ``tray_index``.

    Args:
        robot: the robot model.
        column: the column (the manway's pose in the world).
        trajectory: the trajectory as loaded (in its manway frame).
        tray_index: the upper tray of the transition.
        config: gains and settling time.
        turned: play it in the manway frame turned by pi (the other long side).

    Attributes:
        trajectory: the trajectory in the world frame.
        max_torque_ratio: [-] the largest |tau| / tau_max demanded before clipping.
        max_joint_error: [rad or m] the largest |q_d - q| seen on an actuated joint.
    """

    name = "trajectory"

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        trajectory: library.Trajectory,
        tray_index: int,
        config: PlaybackConfig = PlaybackConfig(),
        turned: bool = False,
    ) -> None:
        super().__init__()
        self.name = trajectory.metadata.name
        self.tray_index, self.turned = tray_index, turned
        self.config = config
        self.trajectory = library.trajectory_in_world(trajectory, column, tray_index, turned)
        self.sampler = library.TrajectorySampler(self.trajectory)
        self.q_d, self.v_d, self.tau_ff = self.sampler.buffers()
        self.controller = TransitionController(robot, config.gains)
        self.retarget = StanceRetarget(robot, config.retarget) if config.retarget else None
        self._contacts = np.zeros(len(library.CONTACT_NAMES), dtype=bool)
        self.max_torque_ratio = 0.0
        self.max_joint_error = 0.0
        self._tick = 0
        self._ticks = 0

    @property
    def duration(self) -> float:
        """[s] length of the trajectory."""
        return self.trajectory.duration

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of the first knot, world frame, pinocchio conventions."""
        return self.trajectory.q[0].copy(), self.trajectory.v[0].copy()

    def start(self, state: RobotState, dt: float) -> None:
        super().start(state, dt)
        self._tick = 0
        self._ticks = int(round((self.duration + self.config.settle) / dt))
        self.max_torque_ratio = self.max_joint_error = 0.0
        if self.retarget is not None:
            self.retarget.reset(state.q, self.trajectory.q[0])
        refusal = self.start_refusal(state.q)
        if refusal:
            self.finish(Status.FAILED, refusal)

    def start_offset(self, q: np.ndarray) -> tuple[float, float, float]:
        """(horizontal distance [m], |yaw difference| [rad], |height difference| [m]) of the
        base of ``q`` (nq,) from the first knot, world frame."""
        first = self.trajectory.q[0]
        distance = float(np.hypot(q[0] - first[0], q[1] - first[1]))
        yaw = abs(yaw_from_xyzw(q[3:7]) - yaw_from_xyzw(first[3:7]))
        yaw = min(yaw, 2.0 * np.pi - yaw)
        return distance, yaw, abs(float(q[2] - first[2]))

    def start_refusal(self, q: np.ndarray) -> str:
        """Why the trajectory cannot start from ``q`` (nq,), or ``""`` if it can."""
        distance, yaw, height = self.start_offset(q)
        bound = self.config.start_tolerance
        if distance <= bound.position and yaw <= bound.yaw and height <= bound.height:
            return ""
        return (
            f"{self.name}: the robot stands {distance * 100:.1f} cm, {np.rad2deg(yaw):.1f} deg "
            f"and {height * 100:.1f} cm (height) from its first knot, beyond the start "
            f"tolerance ({bound.position * 100:.0f} cm, {np.rad2deg(bound.yaw):.0f} deg, "
            f"{bound.height * 100:.0f} cm): re-approach the transition-ready spot"
        )

    @property
    def elapsed(self) -> float:
        """[s] trajectory time of the last command, from its start."""
        return max(self._tick - 1, 0) * self.dt

    def scheduled_feet(self, out: np.ndarray) -> None:
        """Write which feet (FL, FR, RL, RR) the entry schedules in contact at the last
        command's time into ``out`` (4,) bool (what a state estimator is told)."""
        t = min(self.trajectory.start_time + self.elapsed, self.trajectory.end_time)
        self.sampler.contact_state(t, self._contacts)
        np.copyto(out, self._contacts[:4])

    def tick(self, state: RobotState) -> MotorCommand | None:
        if self.status is not Status.RUNNING:
            return None
        if self._tick >= self._ticks:
            self.finish(Status.DONE, f"{self.name} played and settled")
            return None
        trajectory = self.trajectory
        t = min(trajectory.start_time + self._tick * self.dt, trajectory.end_time)
        self._tick += 1
        self.sampler.sample(t, self.q_d, self.v_d, self.tau_ff)
        if self.retarget is not None:
            self.sampler.contact_state(t, self._contacts)
            self.retarget.apply(state.q, self.q_d, self._contacts, self.dt)
        controller = self.controller
        command = controller.compute(state, self.q_d, self.v_d, self.tau_ff)
        self.max_torque_ratio = max(self.max_torque_ratio, controller.torque_ratio)
        act_q = controller.act_q
        self.max_joint_error = max(
            self.max_joint_error, float(np.max(np.abs(self.q_d[act_q] - state.q[act_q])))
        )
        return command
