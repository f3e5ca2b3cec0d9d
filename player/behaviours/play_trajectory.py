"""``PlayTrajectory``: a library trajectory played by the paper's transition controller.

.. math::

    \\tau = \\tau_{ff}(t) + K_p (q_d(t) - q) + K_d (\\dot q_d(t) - \\dot q)

on the actuated joints (sent as a motor command: the drivers apply the PD and clip to the
actuator limits), with :math:`q_d, \\dot q_d, \\tau_{ff}` sampled from the trajectory
mapped from its manway frame to the world for the tray it passes through. The
feed-forward is the optimised torque: gravity compensation alone cannot say how the load is
shared between the feet and the wheel.

A start off the first knot is taken out in two parts (measured on the 2 cm / 5 deg
corners of :class:`StartTolerance`, tests/player/verification/test_start_tolerance.py):

- **Re-anchoring** (:mod:`player.control.start_anchor`): at the start the whole plan is
  moved in the plate's plane onto the measured base, but only by the offset it has room
  for, :class:`~player.control.start_anchor.AnchorLimits`: forward (toward the hole) and
  sideways. A plan moved backward puts the rear feet on the upper plate's edge as they
  come through the hole; a plan turned about the base swings its rear feet 3 cm, onto that
  edge in *down* and onto the hole's end in *up* (both measured).
- **Feedback** for the rest (a start behind the knot, or turned): the stance legs'
  references are rewritten by :class:`~player.control.stance_retarget.StanceRetarget` so
  that the base follows its planned pose in the world over the feet where they stand (and
  roll), and the swing feet and the wheel are kept at their planned heights in the world;
  the same loop takes out a foot landed off its plan and the feet's rolling (joint
  tracking alone carried *up*'s base 4 cm off and its boom onto the plate).

A start outside :class:`StartTolerance` is refused: the behaviour fails at once, naming
the offset, and the robot is held where it stands. After the end the
final knot is held for ``settle`` seconds; then the behaviour is done.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.behaviours.base import Behaviour, Status
from player.control import JointGains, TransitionController
from player.control.stance_retarget import RetargetConfig, StanceRetarget
from player.control.start_anchor import AnchorLimits, anchor_transform, start_offset
from player.messages import MotorCommand, RobotState

# Stiff legs for the closed chains through the feet, softer arm, a stiff lead screw;
# tuned in MuJoCo on the committed down transition.
# The kinds re-anchored at their start, with the wheel kept at its planned height while
# off its plate (``RetargetConfig.wheel_swing``): the transitions, which must start from
# anywhere in the StartTolerance box. An intermediate motion starts where the walker (within
# 1 cm) or a transition left the robot and is played as verified, with the stance and
# swing feedback only: with both, post_up's wheel slid 1.8 cm (then, anchoring off, 1.1 cm)
# against verify's 1 cm in the chained episode of tray 1.
START_CORRECTED_KINDS = ("transition_down", "transition_up")
# [m or rad] the box's edge is inside it: a corner placed exactly computes a hair outside
BOX_ROUNDING = 1e-9
TRANSITION_GAINS = JointGains(
    kp=300.0, kd=5.0, kp_arm=150.0, kd_arm=3.0, kp_linear=5000.0, kd_linear=200.0
)


@dataclass(frozen=True, slots=True)
class StartTolerance:
    """How far from its first knot a trajectory may start: a box in the frame of the first
    knot's heading (the anchoring and the retargeting take the offset out).

    ``verify`` plays every entry from its first knot, and the slow start-offset test
    (tests/player/verification/test_start_tolerance.py) plays *down* and *up* from every
    corner of this box: each passes every criterion of ``verify``. The box covers what the
    approach leaves: the walker arrives within 1 cm and 2 deg (the mission's ready
    tolerance) and the estimator is within 5 mm and 0.6 deg there. Beyond it the playback
    refuses to start, and the mission re-approaches.

    Attributes:
        forward: [m] largest |offset| of the base along the heading.
        left: [m] largest |offset| across it.
        yaw: [rad] largest |heading difference|.
        height: [m] largest |vertical difference| (the robot must stand on the right plate).
    """

    forward: float = 0.02
    left: float = 0.02
    yaw: float = float(np.deg2rad(5.0))
    height: float = 0.03


@dataclass(frozen=True, slots=True)
class PlaybackConfig:
    """Gains of the playback, its stance-leg retargeting and the hold after it.

    ``retarget`` None plays the joints as planned (no correction of the base's offset).
    ``anchor`` None plays the plan where the library put it; otherwise a transition's plan
    (:data:`START_CORRECTED_KINDS`) is moved at the start onto the measured base, by at
    most these limits (:mod:`player.control.start_anchor`), and the retargeting takes out
    the rest.
    """

    gains: JointGains = TRANSITION_GAINS
    settle: float = 1.0  # [s] the final knot held after the trajectory ends
    retarget: RetargetConfig | None = RetargetConfig()
    start_tolerance: StartTolerance = StartTolerance()
    anchor: AnchorLimits | None = AnchorLimits()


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
        self._source, self._column = trajectory, column
        self.trajectory = library.trajectory_in_world(trajectory, column, tray_index, turned)
        self.planned = self.trajectory
        self.sampler = library.TrajectorySampler(self.trajectory)
        self.q_d, self.v_d, self.tau_ff = self.sampler.buffers()
        self.controller = TransitionController(robot, config.gains)
        self._corrected = trajectory.metadata.kind in START_CORRECTED_KINDS
        retarget = config.retarget
        if retarget is not None and not self._corrected:
            retarget = replace(retarget, wheel_swing=False)
        self.retarget = StanceRetarget(robot, retarget) if retarget else None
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
        refusal = self.start_refusal(state.q)
        if refusal:
            self.finish(Status.FAILED, refusal)
            return
        if self.config.anchor is not None and self._corrected:
            anchor = anchor_transform(state.q, self.planned.q[0], self.config.anchor)
            self.trajectory = library.trajectory_in_world(
                self._source, self._column, self.tray_index, self.turned, anchor
            )
            self.sampler = library.TrajectorySampler(self.trajectory)
        if self.retarget is not None:
            self.retarget.reset(state.q, self.trajectory.q[0])

    def start_offset(self, q: np.ndarray) -> tuple[float, float, float, float]:
        """(forward [m], left [m], yaw [rad], height [m]) of the base of ``q`` (nq,) from the
        plan's first knot (before any anchoring), in the frame of the knot's heading."""
        first = self.planned.q[0]
        forward, left, yaw = start_offset(q, first)
        return forward, left, yaw, float(q[2] - first[2])

    def start_refusal(self, q: np.ndarray) -> str:
        """Why the trajectory cannot start from ``q`` (nq,), or ``""`` if it can."""
        forward, left, yaw, height = self.start_offset(q)
        bound, eps = self.config.start_tolerance, BOX_ROUNDING
        if (
            abs(forward) <= bound.forward + eps
            and abs(left) <= bound.left + eps
            and abs(yaw) <= bound.yaw + eps
            and abs(height) <= bound.height + eps
        ):
            return ""
        return (
            f"{self.name}: the robot stands {forward * 100:+.1f} cm forward, "
            f"{left * 100:+.1f} cm left, {np.rad2deg(yaw):+.1f} deg and {height * 100:+.1f} cm "
            f"(height) from its first knot, beyond the start tolerance "
            f"(+-{bound.forward * 100:.0f} cm, +-{bound.left * 100:.0f} cm, "
            f"+-{np.rad2deg(bound.yaw):.0f} deg, +-{bound.height * 100:.0f} cm): re-approach "
            f"the transition-ready spot"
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
