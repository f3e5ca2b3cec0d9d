"""``LocomotionStack``: the walker (safety filter, gait) and the whole-body controller, wired.

One place that builds the locomotion part of the 1 kHz loop so the mission, the tests and
the benchmarks run the same stack; the loop itself is :class:`player.runner.Runner`'s and
the robot is a backend's::

    stack = LocomotionStack.create(column, robot, tray_index=0, dt=backend.dt)
    stack.start(state)
    command = stack.command(state, goal_in_world)     # each tick
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.control import WholeBodyController
from player.locomotion.walker import QuasiStaticWalker, WalkerConfig
from player.messages import MotorCommand, RobotState
from player.safety import SafetyFilter, SafetyFilterConfig

# Control periods per whole-body solve: the QP (and its IK) at 500 Hz, its command held
# for two 1 kHz periods while the motor drivers keep closing the joint impedance on fresh
# encoder readings (the split of Kim et al. 2019's WBIC on the MIT Cheetah 3, and of
# Unitree's 500 Hz low-level examples); the walker, its safety filter and the gait still
# update every period. The measured effect is in the README ("Speed").
CONTROLLER_TICKS = 2


@dataclass
class LocomotionStack:
    """The walker and the controller of one tray.

    Attributes:
        walker: safety filter, gait and footstep planner; updated every period.
        controller: IK, inverse-dynamics QP and impedance; solved every
            ``controller_ticks`` periods (its own period is ``controller_ticks * dt``), its
            command held in between.
        dt: [s] the control period (the backend's).
        controller_ticks: control periods per whole-body solve (:data:`CONTROLLER_TICKS`).
    """

    walker: QuasiStaticWalker
    controller: WholeBodyController
    dt: float
    started: bool = False
    controller_ticks: int = CONTROLLER_TICKS
    _phase: int = field(default=0, init=False, repr=False)
    _command: MotorCommand | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.controller_ticks < 1:
            raise ValueError(f"controller_ticks must be >= 1, got {self.controller_ticks}")
        if not math.isclose(self.controller.dt, self.dt * self.controller_ticks):
            raise ValueError(
                f"the controller's period {self.controller.dt} s is not controller_ticks "
                f"({self.controller_ticks}) x dt ({self.dt} s): build it with "
                "LocomotionStack.create"
            )

    @classmethod
    def create(
        cls,
        column: ColumnGeometry,
        robot: RobotModel,
        tray_index: int,
        dt: float,
        filter_config: SafetyFilterConfig | None = None,
        walker_config: WalkerConfig | None = None,
        controller_ticks: int | None = None,
    ) -> LocomotionStack:
        """The stack for tray ``tray_index``, at control period ``dt`` [s], its whole-body
        controller solved every ``controller_ticks`` periods (default
        :data:`CONTROLLER_TICKS`).

        The filter's barriers are tightened by the walker's bound on how far the measured
        base strays from the filter's point (``WalkerConfig.base_deviation``), so that
        h1, h2 >= 0 hold where the robot really is.
        """
        walker_config = walker_config or WalkerConfig()
        safety = tray_filter(column, tray_index, dt, filter_config, walker_config)
        walker = QuasiStaticWalker(robot, column, tray_index, safety, walker_config)
        ticks = CONTROLLER_TICKS if controller_ticks is None else controller_ticks
        controller = WholeBodyController(robot, friction=column.friction, dt=dt * max(ticks, 1))
        return cls(walker, controller, dt, controller_ticks=ticks)

    def start(self, state: RobotState) -> None:
        """Start the walk from the measured state: footholds, base point, integrator."""
        self.controller.reset(state)
        self.walker.start(state, self.dt)
        self.started = True
        self._phase, self._command = 0, None

    def command(self, state: RobotState, goal_in_world: np.ndarray) -> MotorCommand:
        """One control period toward ``goal_in_world`` [m] (2,): the walker updated, the
        whole-body controller solved on the first call and every ``controller_ticks``-th
        after it; on the calls between, the last command (the same object) is returned.

        Raises:
            InfeasibleQPError: the whole-body QP has no solution.
            UnreachableFootError: a foot target that no leg posture reaches.
        """
        if not self.started:
            self.start(state)
        reference = self.walker.update(state, goal_in_world)
        self._phase -= 1
        if self._phase <= 0 or self._command is None:
            self._phase = self.controller_ticks
            self._command = self.controller.compute(state, reference)
        return self._command


def tray_filter(
    column: ColumnGeometry,
    tray_index: int,
    dt: float,
    filter_config: SafetyFilterConfig | None = None,
    walker_config: WalkerConfig | None = None,
) -> SafetyFilter:
    """The walker's safety filter on tray ``tray_index``: the barriers tightened by the
    walker's bound on how far the measured base strays from the filter's point."""
    walker_config = walker_config or WalkerConfig()
    filter_config = replace(
        filter_config or SafetyFilterConfig(), base_deviation=walker_config.base_deviation
    )
    return SafetyFilter.from_column(column, tray_index, dt, filter_config)
