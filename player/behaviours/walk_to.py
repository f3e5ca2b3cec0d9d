"""``WalkTo``: walk the tray to a goal under the CBF safety filter and footstep replanning.

Each tick the locomotion stack's walker advances the gait toward the goal (and, if one is
given, turns the heading to ``yaw``) and the whole-body controller turns its reference into
the motor command. Done when the walker says it has arrived
(:meth:`QuasiStaticWalker.arrived`); failed when the time budget runs out first.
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
        yaw: [rad] world heading to turn to on the way; None keeps the walker's.

    Attributes:
        landed: (leg, [m] (3,) world) where each swing foot really came down, in order.
        planned: (leg, [m] (3,) world) each footstep plan's target, in order.
    """

    name = "walk"

    def __init__(
        self,
        stack: LocomotionStack,
        goal_in_world: np.ndarray,
        time_budget: float = 90.0,
        label: str = "goal",
        yaw: float | None = None,
    ) -> None:
        super().__init__()
        self.stack = stack
        self.goal = np.asarray(goal_in_world, dtype=float).copy()
        self.time_budget = time_budget
        self.label = label
        self.yaw = yaw
        self._plan: object | None = None
        self.landed: list[tuple[str, np.ndarray]] = []  # (leg, [m] (3,) world) per landing
        self.planned: list[tuple[str, np.ndarray]] = []  # (leg, [m] (3,) world) per plan
        self._pending: list[tuple[str, float, str, np.ndarray]] = []
        self._ticks = 0
        self._max_ticks = 0

    def start(self, state: RobotState, dt: float) -> None:
        super().start(state, dt)
        self._ticks, self._max_ticks = 0, int(self.time_budget / dt)
        if not self.stack.started:
            self.stack.start(state)
        if self.yaw is not None:
            self.stack.walker.turn_to(self.yaw)

    def tick(self, state: RobotState) -> MotorCommand | None:
        walker = self.stack.walker
        if self._ticks > 0 and walker.arrived(self.goal):
            self.finish(Status.DONE, f"{self.label} reached")
            return None
        if self._ticks >= self._max_ticks:
            distance = math.hypot(*(state.q[:2] - self.goal))
            heading = math.degrees(math.remainder(walker.yaw_goal - walker.yaw, 2 * math.pi))
            self.finish(
                Status.FAILED,
                f"{self.label} not reached in {self.time_budget:g} s (base "
                f"{100 * distance:.1f} cm from it, heading {heading:+.1f} deg from its goal)",
            )
            return None
        self._ticks += 1
        command = self.stack.command(state, self.goal)
        self._record_landing(state)
        return command

    def _record_landing(self, state: RobotState) -> None:
        """Note a new footstep plan, and where the previous plan's foot really landed."""
        walker = self.stack.walker
        plan = walker.last_plan
        if plan is self._plan:
            return
        previous = self._plan
        if isinstance(previous, FootstepPlan):  # its swing is over: the foot is down
            landed = walker.footholds[previous.leg_index].copy()
            self.landed.append((previous.leg, landed))
            self._pending.append((topics.LANDED, state.time, previous.leg, landed))
        self._plan = plan
        if plan is not None:
            self.planned.append((plan.leg, plan.target_foot_in_world))
            self._pending.append((topics.FOOTHOLD, state.time, plan.leg, plan.target_foot_in_world))

    def log(self, sink: LogSink, state: RobotState) -> None:
        walker = self.stack.walker
        for topic, time, leg, position in self._pending:
            if topic == topics.LANDED:
                sink.log(topic, time, leg=leg, position=position)
            else:
                sink.log(topic, time, leg=leg, target=position)
        self._pending.clear()
        result = walker.last_filter
        if result is not None:
            sink.log_sample(topics.CBF, state.time, phi=walker.phi, h1=result.h1, h2=result.h2)
