"""``LocomotionStack``: the simulated robot, the walker and the whole-body controller, wired.

One place that builds the 1 kHz locomotion loop (MuJoCo backend -> safety filter and
walker -> whole-body controller) so the mission, the tests and the benchmarks run the same
stack::

    stack = LocomotionStack.create(column, robot)
    while ...:
        state = stack.tick(goal_in_world)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.control import WholeBodyController
from player.locomotion.walker import QuasiStaticWalker, WalkerConfig
from player.messages import RobotState
from player.mujoco_backend import MujocoBackend
from player.safety import SafetyFilter, SafetyFilterConfig


@dataclass
class LocomotionStack:
    """The parts of the loop and the latest measured state.

    Attributes:
        backend: the simulated robot.
        walker: safety filter, gait and footstep planner.
        controller: IK, inverse-dynamics QP and impedance.
        state: the latest measured state.
    """

    backend: MujocoBackend
    walker: QuasiStaticWalker
    controller: WholeBodyController
    state: RobotState

    @classmethod
    def create(
        cls,
        column: ColumnGeometry,
        robot: RobotModel,
        tray_index: int = 0,
        filter_config: SafetyFilterConfig | None = None,
        walker_config: WalkerConfig | None = None,
    ) -> LocomotionStack:
        """Reset the simulated robot on tray ``tray_index`` and start the walker there."""
        backend = MujocoBackend(column, robot)
        state = backend.reset()
        safety = SafetyFilter.from_column(column, tray_index, filter_config)
        walker = QuasiStaticWalker(
            robot, column, tray_index, safety, walker_config or WalkerConfig()
        )
        controller = WholeBodyController(robot, friction=column.friction, dt=backend.dt)
        controller.reset(state)
        walker.start(state, backend.dt)
        return cls(backend, walker, controller, state)

    def tick(self, goal_in_world: np.ndarray) -> RobotState:
        """One control period toward ``goal_in_world`` [m] (2,); returns the new state.

        Raises:
            InfeasibleQPError: the whole-body QP has no solution (the caller should damp).
            UnreachableFootError: a foot target that no leg posture reaches.
        """
        reference = self.walker.update(self.state, goal_in_world)
        tau = self.controller.compute(self.state, reference)
        self.state = self.backend.step(tau)
        return self.state
