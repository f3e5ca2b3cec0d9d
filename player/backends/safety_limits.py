"""``SafetyLimits``: every limit the :class:`~player.backends.safety_layer.SafetyLayer` enforces.

Each limit is one named constant below with its source; :class:`SafetyLimits` gathers them
(frozen, so a run's limits cannot change under it) and :func:`command_bounds` expands them
into per-motor bounds of each :class:`~player.messages.MotorCommand` field, in
``RobotModel.actuated_joint_names`` order.

Sources:

- joint positions: the robot model's limits (the A1's URDF from example-robot-data, the
  arm's table in :mod:`models.robot_description`); for the 12 leg motors intersected with
  the vendor's ``a1_const.h`` (unitree_legged_sdk v3.3.1, the constants in
  :mod:`player.backends.a1_codec`): the tighter of the two on each side;
- joint rates: the model's ``velocityLimit`` (URDF: 21 rad/s for the A1-class motors;
  0.1 m/s for the lead screw);
- feed-forward torques: the model's ``effortLimit`` = ``RobotModel.tau_max`` (33.5 N m;
  250 N for the lead screw), the same bound the drivers clip the demanded torque to;
- gains: derived, see :data:`POSITION_PROTECT_LIMIT`, :data:`LINEAR_ERROR_AT_SATURATION`
  and :data:`RATE_ERROR_FRACTION_AT_SATURATION`;
- power, deadline, staleness: see their constants (ASSUMED where nothing is published).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.robot_model import RobotModel
from player.backends.a1_codec import (
    A1_CALF_MAX,
    A1_CALF_MIN,
    A1_HIP_MAX,
    A1_HIP_MIN,
    A1_THIGH_MAX,
    A1_THIGH_MIN,
)
from player.messages import MOTOR_COMMAND_FIELDS

# ------------------------------------------------------------------------------- gains
# unitree_legged_sdk v3.3.1 safety.h: ``PositionProtect(LowCmd&, LowState&, double limit =
# 0.087); // default limit is 5 degree``: the vendor's largest tolerated gap between the
# commanded and the measured joint position.
POSITION_PROTECT_LIMIT = 0.087  # [rad]
# Design rule (ours): a position gain that saturates the motor at a smaller error than the
# vendor's 5 degrees makes the impedance a bang-bang controller, so
# kp_max = tau_max / POSITION_PROTECT_LIMIT = 33.5 / 0.087 = 385 N m/rad for the A1-class
# motors. For scale: Unitree's unitree_guide (LowlevelCmd.h) uses kp 60/40/80 (hip, thigh,
# calf) on the real A1 and 180/180/300 in simulation; this repository's stiffest command is
# player.behaviours.play_trajectory.TRANSITION_GAINS, kp 300 (legs), 150 (arm).
# ASSUMED for the lead screw (no vendor figure): saturating at 2 cm, 250 / 0.02 = 12500 N/m
# (TRANSITION_GAINS uses 5000 N/m).
LINEAR_ERROR_AT_SATURATION = 0.02  # [m]
# Design rule (ours), ASSUMED: a rate gain that saturates the motor at a rate error of a
# tenth of the joint's speed limit, kd_max = tau_max / (0.1 v_max) = 33.5 / 2.1 = 16 N m s/rad
# (unitree_guide: kd 5/4/7 real, 8/8/15 simulation; TRANSITION_GAINS: kd 5), and
# 250 / 0.01 = 25000 N s/m for the lead screw (TRANSITION_GAINS: 200 N s/m).
RATE_ERROR_FRACTION_AT_SATURATION = 0.1  # [-]

# ------------------------------------------------------------------------------- power
# unitree_legged_sdk v3.3.1 safety.h: ``PowerProtect(LowCmd&, LowState&, int)``, "input
# factor: 1~10, means 10%~100% power limit"; its private ``int WattLimit`` is in watts ("When
# limit to 100, you can triger it with 4 hands shaking"). The 100 % value lives in the
# closed library and is not published. ASSUMED: 1000 W of estimated mechanical power over
# all motors, ten times the level the vendor says shaking the legs by hand reaches.
MAX_POWER = 1000.0  # [W] ASSUMED

# ---------------------------------------------------------------------------- watchdog
# ASSUMED (ours): a period over 1.5 control periods is a missed deadline, and more than 5
# in a row (5 ms late or more at 1 kHz) means the loop has lost real time: damp.
DEADLINE_FACTOR = 1.5  # [-] deadline = DEADLINE_FACTOR * dt
MAX_MISSED_TICKS = 5  # consecutive missed deadlines tolerated

# --------------------------------------------------------------------------- staleness
# ASSUMED (ours): 20 ticks (20 ms at 1 kHz) without a new state; a foot moving at 0.5 m/s
# goes 1 cm blind. (The SDK's own link report counts lost packets per 100 ms.)
STALE_TICKS = 20  # consecutive measurements whose time did not advance

# ------------------------------------------------------------------------------ events
EVENT_PERIOD = 1.0  # [s] of robot time between two reports of the same clamp (ours)

FIELDS = MOTOR_COMMAND_FIELDS  # the rows of the bounds

_A1_LEG_LIMITS = {  # a1_const.h (v3.3.1) by joint part [rad]
    "hip": (A1_HIP_MIN, A1_HIP_MAX),
    "thigh": (A1_THIGH_MIN, A1_THIGH_MAX),
    "calf": (A1_CALF_MIN, A1_CALF_MAX),
}


@dataclass(frozen=True, slots=True)
class SafetyLimits:
    """The safety layer's limits; defaults are the constants of this module.

    Attributes:
        max_power: [W] largest estimated mechanical power sum |tau_demanded_i dq_i|.
        position_error_at_saturation: [rad] rotary kp_max = tau_max / this.
        linear_error_at_saturation: [m] linear kp_max = tau_max / this.
        rate_error_fraction_at_saturation: [-] kd_max = tau_max / (this * v_max).
        deadline: [s] longest period between two ``step`` calls before it counts as a
            missed deadline; ``None``: ``deadline_factor * dt``; ``math.inf`` disables the
            watchdog (a simulation that runs slower than real time).
        deadline_factor: [-] the deadline in control periods when ``deadline`` is ``None``.
        max_missed_ticks: consecutive missed deadlines tolerated; one more latches damping.
        stale_ticks: consecutive measurements whose time did not advance that latch damping.
        event_period: [s] robot time between two reports of the same clamp.
    """

    max_power: float = MAX_POWER
    position_error_at_saturation: float = POSITION_PROTECT_LIMIT
    linear_error_at_saturation: float = LINEAR_ERROR_AT_SATURATION
    rate_error_fraction_at_saturation: float = RATE_ERROR_FRACTION_AT_SATURATION
    deadline: float | None = None
    deadline_factor: float = DEADLINE_FACTOR
    max_missed_ticks: int = MAX_MISSED_TICKS
    stale_ticks: int = STALE_TICKS
    event_period: float = EVENT_PERIOD

    def __post_init__(self) -> None:
        positive = {
            "max_power": self.max_power,
            "position_error_at_saturation": self.position_error_at_saturation,
            "linear_error_at_saturation": self.linear_error_at_saturation,
            "rate_error_fraction_at_saturation": self.rate_error_fraction_at_saturation,
            "deadline_factor": self.deadline_factor,
            "event_period": self.event_period,
        }
        if self.deadline is not None:
            positive["deadline"] = self.deadline
        for name, value in positive.items():
            if not value > 0.0:
                raise ValueError(f"SafetyLimits.{name} must be > 0, got {value}")
        if self.max_missed_ticks < 0 or self.stale_ticks < 1:
            raise ValueError(
                "SafetyLimits needs max_missed_ticks >= 0 and stale_ticks >= 1, got "
                f"{self.max_missed_ticks} and {self.stale_ticks}"
            )

    def deadline_for(self, dt: float) -> float:
        """[s] the watchdog's deadline for a control period ``dt`` [s]."""
        return self.deadline if self.deadline is not None else self.deadline_factor * dt


@dataclass(frozen=True, slots=True)
class CommandBounds:
    """Per-motor bounds of each command field, (n_act,) each, actuated-joint order.

    Attributes:
        q_lower: [rad or m] lowest commanded position.
        q_upper: [rad or m] highest commanded position.
        dq_max: [rad/s or m/s] largest commanded rate magnitude.
        kp_max: [N m / rad or N / m] largest position gain (the lowest is 0).
        kd_max: [N m s / rad or N s / m] largest rate gain (the lowest is 0).
        tau_max: [N m or N] largest feed-forward torque magnitude.
    """

    q_lower: np.ndarray
    q_upper: np.ndarray
    dq_max: np.ndarray
    kp_max: np.ndarray
    kd_max: np.ndarray
    tau_max: np.ndarray

    def lower(self) -> np.ndarray:
        """(5, n_act) lower bounds, one row per field of :data:`FIELDS`."""
        zeros = np.zeros_like(self.kp_max)
        return np.stack([self.q_lower, -self.dq_max, zeros, zeros, -self.tau_max])

    def upper(self) -> np.ndarray:
        """(5, n_act) upper bounds, one row per field of :data:`FIELDS`."""
        return np.stack([self.q_upper, self.dq_max, self.kp_max, self.kd_max, self.tau_max])


def command_bounds(robot: RobotModel, limits: SafetyLimits = SafetyLimits()) -> CommandBounds:
    """The bounds of every command field for ``robot``'s motors under ``limits``."""
    model = robot.model
    names = robot.actuated_joint_names
    q_index = np.array([robot.joint_q_index(n) for n in names])
    v_index = np.asarray(robot.actuated_v_indices)
    q_lower = model.lowerPositionLimit[q_index].astype(float)
    q_upper = model.upperPositionLimit[q_index].astype(float)
    for i, name in enumerate(names):
        part = name.split("_")[1] if name[:2] in ("FL", "FR", "RL", "RR") else ""
        if part in _A1_LEG_LIMITS:
            low, high = _A1_LEG_LIMITS[part]
            q_lower[i], q_upper[i] = max(q_lower[i], low), min(q_upper[i], high)
    dq_max = model.velocityLimit[v_index].astype(float)
    tau_max = robot.tau_max.astype(float)
    linear = np.array(
        [model.joints[model.getJointId(n)].shortname().startswith("JointModelP") for n in names]
    )
    error = np.where(linear, limits.linear_error_at_saturation, limits.position_error_at_saturation)
    kp_max = tau_max / error
    kd_max = tau_max / (limits.rate_error_fraction_at_saturation * dq_max)
    if not (np.all(q_lower < q_upper) and np.all(dq_max > 0.0) and np.all(tau_max > 0.0)):
        raise ValueError("command_bounds: the robot model has an empty or non-positive limit")
    return CommandBounds(q_lower, q_upper, dq_max, kp_max, kd_max, tau_max)
