"""``WalkTo``: walk the tray to a goal under the CBF safety filter and footstep replanning.

Each tick the locomotion stack's walker advances the gait toward the goal and the
whole-body controller turns its reference into the motor command. Done when the walker
says it has arrived (:meth:`QuasiStaticWalker.arrived`); failed when the time budget runs
out first.
"""

from __future__ import annotations

import math

import numpy as np

from player.behaviours.base import Behaviour, LogSink, Status
from player.gait import FootstepPlan
from player.locomotion import LocomotionStack
from player.logging import topics
from player.messages import MotorCommand, RobotState


class WalkTo(Behaviour):
    """Walks to ``goal_in_world`` [m] (2,) within ``time_budget`` [s].

    Args:
        stack: the tray's locomotion stack (kept across behaviours: footholds, phi).
        goal_in_world: [m] (2,) the goal of the filter's base point, world x-y.
        time_budget: [s] robot time allowed.
        label: name used in events and reasons (e.g. ``"waypoint 2"``).
    """

    name = "walk"

    def __init__(
        self,
        stack: LocomotionStack,
        goal_in_world: np.ndarray,
        time_budget: float = 90.0,
        label: str = "goal",
    ) -> None:
        super().__init__()
        self.stack = stack
        self.goal = np.asarray(goal_in_world, dtype=float).copy()
        self.time_budget = time_budget
        self.label = label
        self._plan: object | None = None
        self._ticks = 0
        self._max_ticks = 0

    def start(self, state: RobotState, dt: float) -> None:
        super().start(state, dt)
        self._ticks, self._max_ticks = 0, int(self.time_budget / dt)
        if not self.stack.started:
            self.stack.start(state)

    def tick(self, state: RobotState) -> MotorCommand | None:
        walker = self.stack.walker
        if self._ticks > 0 and walker.arrived(self.goal):
            self.finish(Status.DONE, f"{self.label} reached")
            return None
        if self._ticks >= self._max_ticks:
            distance = math.hypot(*(state.q[:2] - self.goal))
            self.finish(
                Status.FAILED,
                f"{self.label} not reached in {self.time_budget:g} s (base "
                f"{100 * distance:.1f} cm from it)",
            )
            return None
        self._ticks += 1
        return self.stack.command(state, self.goal)

    def log(self, sink: LogSink, state: RobotState) -> None:
        walker = self.stack.walker
        plan = walker.last_plan
        if plan is not self._plan:
            previous = self._plan
            if isinstance(previous, FootstepPlan):  # its swing is over: the foot is down
                landed = walker.footholds[previous.leg_index]
                sink.log(topics.LANDED, state.time, leg=previous.leg, position=landed)
            self._plan = plan
            if plan is not None:
                sink.log(
                    topics.FOOTHOLD, state.time, leg=plan.leg, target=plan.target_foot_in_world
                )
        result = walker.last_filter
        if result is not None:
            sink.log_sample(topics.CBF, state.time, phi=walker.phi, h1=result.h1, h2=result.h2)
