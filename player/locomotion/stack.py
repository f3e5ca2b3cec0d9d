"""``LocomotionStack``: the walker (safety filter, gait) and the whole-body controller, wired.

One place that builds the locomotion part of the 1 kHz loop so the mission, the tests and
the benchmarks run the same stack; the loop itself is :class:`player.runner.Runner`'s and
the robot is a backend's::

    stack = LocomotionStack.create(column, robot, tray_index=0, dt=backend.dt)
    stack.start(state)
    command = stack.command(state, goal_in_world)     # each tick
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.control import WholeBodyController
from player.locomotion.walker import QuasiStaticWalker, WalkerConfig
from player.messages import MotorCommand, RobotState
from player.safety import SafetyFilter, SafetyFilterConfig


@dataclass
class LocomotionStack:
    """The walker and the controller of one tray, sharing one control period.

    Attributes:
        walker: safety filter, gait and footstep planner.
        controller: IK, inverse-dynamics QP and impedance.
        dt: [s] the control period (the backend's).
    """

    walker: QuasiStaticWalker
    controller: WholeBodyController
    dt: float
    started: bool = False

    @classmethod
    def create(
        cls,
        column: ColumnGeometry,
        robot: RobotModel,
        tray_index: int,
        dt: float,
        filter_config: SafetyFilterConfig | None = None,
        walker_config: WalkerConfig | None = None,
    ) -> LocomotionStack:
        """The stack for tray ``tray_index``, at control period ``dt`` [s].

        The filter's barriers are tightened by the walker's bound on how far the measured
        base strays from the filter's point (``WalkerConfig.base_deviation``), so that
        h1, h2 >= 0 hold where the robot really is.
        """
        walker_config = walker_config or WalkerConfig()
        safety = tray_filter(column, tray_index, dt, filter_config, walker_config)
        walker = QuasiStaticWalker(robot, column, tray_index, safety, walker_config)
        controller = WholeBodyController(robot, friction=column.friction, dt=dt)
        return cls(walker, controller, dt)

    def start(self, state: RobotState) -> None:
        """Start the walk from the measured state: footholds, base point, integrator."""
        self.controller.reset(state)
        self.walker.start(state, self.dt)
        self.started = True

    def command(self, state: RobotState, goal_in_world: np.ndarray) -> MotorCommand:
        """One control period toward ``goal_in_world`` [m] (2,).

        Raises:
            InfeasibleQPError: the whole-body QP has no solution.
            UnreachableFootError: a foot target that no leg posture reaches.
        """
        if not self.started:
            self.start(state)
        return self.controller.compute(state, self.walker.update(state, goal_in_world))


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
