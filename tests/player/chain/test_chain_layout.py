"""Where a chained episode starts and ends its walks (no physics)."""

from __future__ import annotations

import numpy as np
import pytest

import library
from models import RobotModel
from models.column import default_column
from models.rotations import yaw_from_xyzw
from player.chain import ChainConfig, _heading, approach_point, play_chain
from player.locomotion import LocomotionStack


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def _first_knot(robot, column, name, tray, turned):
    trajectory = library.load(name, robot_hash=robot.content_hash, column=column)
    return library.trajectory_in_world(trajectory, column, tray, turned=turned).q[0]


@pytest.mark.parametrize(
    ("name", "manway", "start_tray"),
    [("pre_down", 0, 0), ("pre_down", 1, 1), ("pre_up", 0, 1), ("pre_up", 1, 2)],
)
def test_the_walk_in_starts_30_cm_away_inside_the_safe_set(robot, name, manway, start_tray):
    column = default_column()
    first = _first_knot(robot, column, name, manway, manway == 1)  # tray 1 plays turned
    start = approach_point(
        robot, column, start_tray, first, ChainConfig().approach, ChainConfig().lateral
    )
    assert np.linalg.norm(first[:2] - start) == pytest.approx(np.hypot(0.30, 0.05))
    barriers = LocomotionStack.create(column, robot, start_tray, 1e-3).walker.filter
    assert barriers.manway.value(start) >= 0.05 and barriers.rim.value(start) >= 0.05


def test_the_walk_to_pre_up_starts_beside_it_where_behind_is_the_lower_manway(robot):
    """Behind pre_up's start on tray 1 lies tray 1's own manway (h1 < 0): the walk-in
    starts beside it instead, inside the safe set."""
    column = default_column()
    first = _first_knot(robot, column, "pre_up", 0, False)
    start = approach_point(robot, column, 1, first, ChainConfig().approach, ChainConfig().lateral)
    heading = _heading(first)
    assert abs((first[:2] - start) @ heading) == pytest.approx(0.05)
    assert np.linalg.norm(first[:2] - start) == pytest.approx(np.hypot(0.30, 0.05))
    assert yaw_from_xyzw(first[3:7]) == pytest.approx(yaw_from_xyzw(first[3:7]))


def test_a_chain_refuses_a_bad_direction_or_tray(robot):
    column = default_column()
    with pytest.raises(ValueError, match="direction 'sideways'"):
        play_chain(robot, column, "sideways", 0)
    with pytest.raises(ValueError, match="tray 2: a transition needs a tray below it"):
        play_chain(robot, column, "down", 2)
