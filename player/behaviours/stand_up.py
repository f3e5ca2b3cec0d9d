"""``StandUp``: from whatever posture the robot is measured in to the stance, without a jump.

A robot powered on lies with its legs folded; a controller that commands the stance at
once with its full gains demands ``kp (q_stand - q)`` of up to ~1 rad of error at once, a
torque spike the drivers clip and the legs slam. Instead, from the joints measured at
start ``q_0``, over the stand's ``duration`` T (time t since start):

.. math::

    q_{ref}(t) = q_0 + b(t/T)\\,(q_{stand} - q_0), \\quad
    \\dot q_{ref}(t) = \\frac{b'(t/T)}{T}\\,(q_{stand} - q_0), \\qquad
    b(s) = 10 s^3 - 15 s^4 + 6 s^5

    k_p(t) = r(t) K_p, \\quad k_d(t) = d + r(t) (K_d - d), \\quad
    r(t) = b(\\min(t / T_{gain}, 1)), \\qquad \\tau(t) = b(t/T)\\,\\tau_g(q_{stand})

so at t = 0 the target is the measured posture (clipped into the joint bounds), the
position gain is zero and only the damping d acts; the target moves with zero rate and
acceleration at both ends; the gains reach the hold's ``K_p, K_d`` over ``gain_ramp``;
and the stance's gravity torques :func:`~player.behaviours.hold.static_gravity_torques`
come in as the posture arrives. The stand is done once t >= T and every actuated joint
is within ``tolerance`` of the stance; it fails, naming the worst joint, if that has not
happened ``settle`` after T. The physics case (lying -> standing through the A1 link and
the safety layer, nothing clamped) is in ``tests/player/backends/test_a1_backend.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.blend import min_jerk, min_jerk_rate
from models.robot_model import RobotModel
from player.backends.base import DAMPING
from player.behaviours.base import Behaviour, Status
from player.behaviours.hold import HOLD_GAINS, static_gravity_torques
from player.control.joint_gains import JointGains
from player.indexing import as_slice
from player.messages import MotorCommand, RobotState


@dataclass(frozen=True, slots=True)
class StandUpConfig:
    """How a stand-up goes.

    Attributes:
        gains: the gains at the end (the hold's).
        duration: [s] T, the posture's path from the measured pose to the stance.
        gain_ramp: [s] time for the gains to rise from damping to ``gains``.
        start_damping: [N m s / rad or N s / m] d, the rate gain at t = 0.
        tolerance: [rad or m] worst joint error at which the robot counts as standing.
        settle: [s] after ``duration``, how long the joints may take to reach
            ``tolerance`` before the stand fails.
    """

    gains: JointGains = HOLD_GAINS
    duration: float = 2.5
    gain_ramp: float = 0.25
    start_damping: float = DAMPING
    tolerance: float = 0.05
    settle: float = 1.0

    def __post_init__(self) -> None:
        for name in ("duration", "gain_ramp", "tolerance", "settle"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"StandUpConfig.{name} must be > 0, got {getattr(self, name)}")
        if not self.start_damping >= 0.0:
            raise ValueError(f"StandUpConfig.start_damping must be >= 0, got {self.start_damping}")


class StandUp(Behaviour):
    """Stands the robot up from the posture measured at start.

    Args:
        robot: the robot model.
        q_stand: (nq,) the stance (default: ``robot.standing_configuration()``; only its
            actuated joints are used).
        config: gains, timing and tolerance.
        bounds: (lower, upper), each (n_act,) [rad or m]: the joint targets stay inside
            them (default: the model's limits). Pass the safety layer's
            (``layer.bounds.q_lower``, ``layer.bounds.q_upper``) so it clamps
            nothing: a robot lying on its calves' hard stops starts a hair beyond the
            vendor's limit.
    """

    name = "stand up"

    def __init__(
        self,
        robot: RobotModel,
        q_stand: np.ndarray | None = None,
        config: StandUpConfig = StandUpConfig(),
        bounds: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        super().__init__()
        self.robot, self.config = robot, config
        stance = robot.standing_configuration() if q_stand is None else np.asarray(q_stand)
        self._act_q = as_slice(
            np.array([robot.joint_q_index(n) for n in robot.actuated_joint_names])
        )
        self._target = stance[self._act_q].astype(float)
        self._gravity = static_gravity_torques(robot, stance)
        self._kp, self._kd = config.gains.vectors(robot)
        if bounds is None:
            bounds = (
                robot.model.lowerPositionLimit[self._act_q],
                robot.model.upperPositionLimit[self._act_q],
            )
        self._lower = np.asarray(bounds[0], dtype=float).copy()
        self._upper = np.asarray(bounds[1], dtype=float).copy()
        if np.any(self._target < self._lower) or np.any(self._target > self._upper):
            raise ValueError("StandUp: the stance is outside the joint bounds")
        self._q0 = self._target.copy()
        self._delta = np.zeros_like(self._target)
        self._error = np.zeros_like(self._target)
        self.command = MotorCommand.zeros(self._target.size)

    def start(self, state: RobotState, dt: float) -> None:
        super().start(state, dt)
        np.clip(state.q[self._act_q], self._lower, self._upper, out=self._q0)
        np.subtract(self._target, self._q0, out=self._delta)

    def tick(self, state: RobotState) -> MotorCommand | None:
        config, command = self.config, self.command
        t = state.time - self.start_time
        if t >= config.duration - 1e-9:
            np.subtract(state.q[self._act_q], self._target, out=self._error)
            np.abs(self._error, out=self._error)
            worst = int(np.argmax(self._error))
            if self._error[worst] <= config.tolerance:
                self.finish(Status.DONE, f"standing: worst joint error {self._error[worst]:.3f}")
                return None
            if t >= config.duration + config.settle - 1e-9:
                name = self.robot.actuated_joint_names[worst]
                self.finish(
                    Status.FAILED,
                    f"not standing {config.settle:g} s after the stand: {name} is "
                    f"{self._error[worst]:.3f} from the stance (tolerance {config.tolerance:g})",
                )
                return None
        posture = float(min_jerk(t / config.duration))
        ramp = float(min_jerk(t / config.gain_ramp))
        np.multiply(self._delta, posture, out=command.q)
        np.add(command.q, self._q0, out=command.q)
        np.multiply(
            self._delta, float(min_jerk_rate(t / config.duration)) / config.duration, out=command.dq
        )
        np.multiply(self._kp, ramp, out=command.kp)
        np.multiply(self._kd, ramp, out=command.kd)
        np.add(command.kd, (1.0 - ramp) * config.start_damping, out=command.kd)
        np.multiply(self._gravity, posture, out=command.tau)
        return command
