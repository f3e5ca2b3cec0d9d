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

# Control periods per whole-body solve: the QP (and its IK) at 500 Hz, the command it
# makes held for two 1 kHz periods, during which the motor drivers keep closing the joint
# impedance on fresh encoder readings (the split of Kim et al. 2019's WBIC on the MIT
# Cheetah 3, 500 Hz, and of Unitree's 500 Hz low-level examples). The walker, its safety
# filter and the gait still update every period. Measured on tray 0's default route
# (bench_walk_route, two runs side by side): min h1 0.8016 / 0.8012, min h2 0.1043 both,
# base deviation 8.84 / 8.83 cm, torque ratio 0.525 / 0.523, 116.6 s simulated in 33.7 s
# of wall time instead of 49.6 s.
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
    _phase: int = 0
    _command: MotorCommand | None = None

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
        if ticks < 1:
            raise ValueError(f"controller_ticks must be >= 1, got {ticks}")
        controller = WholeBodyController(robot, friction=column.friction, dt=dt * ticks)
        return cls(walker, controller, dt, controller_ticks=ticks)

    def start(self, state: RobotState) -> None:
        """Start the walk from the measured state: footholds, base point, integrator."""
        self.controller.reset(state)
        self.walker.start(state, self.dt)
        self.started = True
        self._phase, self._command = 0, None

    def command(self, state: RobotState, goal_in_world: np.ndarray) -> MotorCommand:
        """One control period toward ``goal_in_world`` [m] (2,).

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
