"""``MockBackend``: a scripted robot for fast unit tests of loops and behaviours.

It needs no simulator: the robot stays where it was placed (or moves as a given
``dynamics`` function says), time advances by ``dt`` per step, every command is recorded,
and faults can be scheduled at chosen ticks. Its IMU reads the state's orientation and
rate, and the accelerometer of a robot at rest.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel
from player.backends.base import DAMPING, Backend
from player.exceptions import BackendError
from player.messages import ImuReading, Measurement, MotorCommand, RobotState

Dynamics = Callable[[RobotState, MotorCommand, float], RobotState]


class MockBackend(Backend):
    """A scripted robot.

    Args:
        robot: the robot model (joint order of the measurements).
        q: (nq,) initial configuration, pinocchio conventions.
        dt: [s] control period.
        dynamics: ``(state, command, dt) -> next state``; default: the robot stays still.
        faults: tick index -> exception raised by the ``step`` of that tick (0 is the first).
        truth: whether measurements carry the true state (as in simulation).

    Attributes:
        commands: copies of every command stepped (``damp`` records the damping command).
        damped: number of ``damp`` calls.
        closed: whether ``close`` was called.
    """

    def __init__(
        self,
        robot: RobotModel,
        q: np.ndarray,
        dt: float = 0.001,
        dynamics: Dynamics | None = None,
        faults: dict[int, Exception] | None = None,
        truth: bool = True,
    ) -> None:
        self.robot = robot
        self.dt = dt
        self.dynamics = dynamics
        self.faults = dict(faults or {})
        self.truth = truth
        self._initial = RobotState(0.0, np.asarray(q, dtype=float).copy(), np.zeros(robot.nv))
        self._state = self._initial
        self._act_q = np.array([robot.joint_q_index(n) for n in robot.actuated_joint_names])
        self._act_v = np.asarray(robot.actuated_v_indices)
        self._damping = MotorCommand.damping(np.full(self._act_v.size, DAMPING))
        self._ticks = 0
        self._started = False
        self.commands: list[MotorCommand] = []
        self.damped = 0
        self.closed = False

    def reset(self) -> Measurement:
        self._state, self._ticks, self._started = self._initial, 0, True
        return self._measure()

    def step(self, command: MotorCommand) -> Measurement:
        if not self._started:
            raise BackendError("MockBackend.step called before reset")
        fault = self.faults.pop(self._ticks, None)
        self._ticks += 1
        if fault is not None:
            raise fault
        self.commands.append(
            MotorCommand(
                *(np.copy(a) for a in (command.q, command.dq, command.kp, command.kd, command.tau))
            )
        )
        state = self._state
        moved = state if self.dynamics is None else self.dynamics(state, command, self.dt)
        self._state = replace(moved, time=state.time + self.dt)
        return self._measure()

    def damp(self) -> Measurement:
        self.damped += 1
        return self.step(self._damping)

    def close(self) -> None:
        self.closed = True

    def _specific_force(self, state: RobotState) -> np.ndarray:
        """[m/s^2] (3,) what an accelerometer at rest reads: minus gravity, base frame."""
        rotation = pin.Quaternion(state.q[3:7]).toRotationMatrix()
        return -(rotation.T @ self.robot.model.gravity.linear)

    def _measure(self) -> Measurement:
        state = self._state
        n_act = self._act_v.size
        return Measurement(
            time=state.time,
            joint_position=state.q[self._act_q],
            joint_velocity=state.v[self._act_v],
            joint_torque=np.zeros(n_act),
            imu=ImuReading(state.q[3:7].copy(), state.v[3:6].copy(), self._specific_force(state)),
            foot_force=np.zeros(4),
            true_state=state if self.truth else None,
        )
