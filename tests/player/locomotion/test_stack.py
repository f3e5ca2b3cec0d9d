"""LocomotionStack wires walker and controller; the runner steps it one period per tick."""

import numpy as np
import pytest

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


class CountingController:
    """Stands in for the whole-body controller: counts its solves, returns a new command."""

    def __init__(self, dt):
        self.dt, self.solves = dt, 0

    def reset(self, state):
        pass

    def compute(self, state, reference):
        self.solves += 1
        return object()


class StillWalker:
    def start(self, state, dt):
        pass

    def update(self, state, goal):
        return None


def test_the_controller_is_solved_every_controller_ticks_periods_and_restarts_with_start():
    stack = LocomotionStack(StillWalker(), CountingController(0.002), 0.001, controller_ticks=2)
    commands = [stack.command(None, None) for _ in range(6)]
    assert stack.controller.solves == 3
    assert commands[0] is commands[1] and commands[1] is not commands[2]  # held, then new
    assert commands[2] is commands[3] and commands[4] is commands[5]
    stack.start(None)  # a new walk: the held command is dropped, the first call solves
    assert stack.command(None, None) is not commands[5] and stack.controller.solves == 4


def test_a_controller_period_that_does_not_match_is_refused():
    with pytest.raises(ValueError, match="not controller_ticks"):
        LocomotionStack(StillWalker(), CountingController(0.001), 0.001, controller_ticks=2)
    with pytest.raises(ValueError, match="controller_ticks must be >= 1"):
        LocomotionStack(StillWalker(), CountingController(0.0), 0.001, controller_ticks=0)
