"""LocomotionStack wires backend, walker and controller; one tick advances one period."""

import numpy as np

from models import RobotModel, default_column
from player.locomotion import LocomotionStack


def test_ticks_hold_the_robot_at_its_start_when_the_goal_is_there():
    stack = LocomotionStack.create(default_column(), RobotModel())
    start = stack.state.q[:3].copy()
    goal = start[:2].copy()
    for _ in range(500):
        state = stack.tick(goal)
    assert abs(state.time - 500 * stack.backend.dt) < 1e-9
    assert np.linalg.norm(state.q[:3] - start) < 0.01
    assert stack.walker.standing
