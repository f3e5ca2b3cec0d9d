"""LocomotionStack wires walker and controller; the runner steps it one period per tick."""

import numpy as np

from models import RobotModel, default_column
from player.backends import MujocoBackend
from player.behaviours import Status, WalkTo
from player.locomotion import LocomotionStack
from player.runner import Runner


def test_a_walk_to_where_the_robot_stands_is_done_in_place():
    column, robot = default_column(), RobotModel()
    with MujocoBackend(column, robot) as backend:
        runner = Runner(backend, robot)
        state = runner.reset()
        start = state.q[:3].copy()
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        result = runner.run(WalkTo(stack, start[:2], time_budget=5.0))
    assert result.ok, result.reason
    assert 0 < result.ticks < 5000
    assert abs(result.state.time - result.ticks * backend.dt) < 1e-9
    assert np.linalg.norm(result.state.q[:3] - start) < 0.01
    assert stack.walker.standing


def test_a_goal_out_of_time_fails_and_holds():
    column, robot = default_column(), RobotModel()
    with MujocoBackend(column, robot) as backend:
        runner = Runner(backend, robot)
        state = runner.reset()
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        goal = state.q[:2] + np.array([0.3, 0.0])
        result = runner.run(WalkTo(stack, goal, time_budget=0.5, label="far goal"))
        held = runner.state
    assert result.status is Status.FAILED
    assert "far goal not reached in 0.5 s" in result.reason
    assert result.ticks == 500
    assert held.time > result.state.time + 0.99  # then held for the runner's hold time
    assert np.linalg.norm(held.q[:3] - result.state.q[:3]) < 0.01
