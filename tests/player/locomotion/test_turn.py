"""The walker turns round in place by stepping (the mission needs it on every new tray:
the manways alternate, so the next hole lies behind the robot after a post-motion)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import default_column
from models.robot_model import RobotModel, base_roll_pitch
from models.rotations import yaw_from_xyzw
from player.backends import MujocoBackend
from player.behaviours.walk_to import WalkTo
from player.locomotion import LocomotionStack
from player.runner import Runner

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def turned() -> dict:
    """Tray 1, from where post_down leaves the robot (facing +x), turn to face -x and step
    back 19 cm: the mission's walk to tray 1's search pose."""
    robot, column = RobotModel(), default_column()
    tray = 1
    q0 = robot.standing_configuration(
        x=0.364, y=0.0, yaw=0.0, ground_height=column.trays[tray].height
    )
    worst = {"tilt": 0.0, "yaw_step": 0.0}
    with MujocoBackend(column, robot) as backend:
        stack = LocomotionStack.create(column, robot, tray, backend.dt)
        last = [0.0]

        def watch(state, _command) -> None:
            worst["tilt"] = max(worst["tilt"], *map(abs, base_roll_pitch(state.q)))
            yaw = stack.walker.yaw
            worst["yaw_step"] = max(worst["yaw_step"], abs(math.remainder(yaw - last[0], math.tau)))
            last[0] = yaw

        runner = Runner(backend, robot, on_tick=watch)
        runner.adopt(backend.set_state(q0, np.zeros(robot.nv)))
        walk = WalkTo(stack, np.array([0.55, 0.0]), 90.0, "search pose", yaw=math.pi)
        result = runner.run(walk)
    return {"result": result, "walk": walk, "worst": worst, "column": column, "stack": stack}


def test_the_robot_turns_round_and_reaches_the_pose(turned) -> None:
    result = turned["result"]
    assert result.ok, result.reason
    q = result.state.q
    assert abs(math.remainder(yaw_from_xyzw(q[3:7]) - math.pi, math.tau)) < math.radians(1.0)
    assert np.hypot(*(q[:2] - [0.55, 0.0])) < 0.02
    assert result.state.time < 60.0  # pi in well under a minute
    assert result.max_torque_ratio <= 1.0


def test_the_body_turns_smoothly_and_stays_level(turned) -> None:
    worst = turned["worst"]
    assert worst["tilt"] < 0.1
    assert worst["yaw_step"] < 1e-3  # [rad] per tick: blended, never a jump


def test_every_foot_landed_on_solid_plate(turned) -> None:
    column = turned["column"]
    landed = turned["walk"].landed
    assert len(landed) > 30  # the turn is made of steps
    for _leg, position in landed:
        assert column.is_on_plate(1, position[:2], margin=0.05), position
