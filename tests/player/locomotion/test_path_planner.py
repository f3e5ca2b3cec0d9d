"""The mission's path planner round the manway: straight where the safe set allows, round
the filter's ellipse where the goal lies behind it, and a clear refusal otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from models import default_column
from player.locomotion import LocomotionStack
from player.locomotion.path_planner import PathError, plan_path, segment_is_safe
from player.safety import RimBarrier


@pytest.fixture(scope="module")
def barriers():
    robot_free = LocomotionStack.create(default_column(), _robot(), 0, 1e-3).walker.filter
    return robot_free.manway, robot_free.rim


def _robot():
    from models.robot_model import RobotModel

    return RobotModel()


def test_a_clear_segment_is_walked_straight(barriers) -> None:
    manway, rim = barriers
    start, goal = np.array([-0.55, 0.0]), np.array([-0.30, 0.35])
    assert segment_is_safe(start, goal, manway, rim)
    path = plan_path(start, goal, manway, rim)
    assert len(path) == 1 and np.allclose(path[0], goal)


def test_a_goal_behind_the_ellipse_is_reached_round_it(barriers) -> None:
    manway, rim = barriers
    # the route's far corners, either side of the hole: the straight line crosses the
    # ellipse, the rim leaves room only on the tray centre's side
    start, goal = np.array([-0.066, -0.55]), np.array([-0.066, 0.55])
    assert not segment_is_safe(start, goal, manway, rim)  # straight through the ellipse
    path = plan_path(start, goal, manway, rim)
    assert len(path) >= 2 and np.allclose(path[-1], goal)
    points = [start, *path]
    for a, b in zip(points, points[1:], strict=False):
        assert segment_is_safe(a, b, manway, rim, step=0.002)
    length = sum(float(np.hypot(*(b - a))) for a, b in zip(points, points[1:], strict=False))
    assert length < 1.05 * _round_trip_bound(start, goal, manway)


def _round_trip_bound(start, goal, manway) -> float:
    """Half the perimeter of the node ellipse plus the two approaches: a path hugging the
    ellipse is at most about this long."""
    a, b = manway.semi_axis_long * 1.08, manway.semi_axis_short * 1.08
    half = np.pi * (3 * (a + b) - np.sqrt((3 * a + b) * (a + 3 * b))) / 2
    centre = manway.center_in_world
    return half + float(np.hypot(*(start - centre)) + np.hypot(*(goal - centre))) - a - b


def test_outside_the_safe_set_and_no_passage_are_refused(barriers) -> None:
    manway, rim = barriers
    with pytest.raises(PathError, match=r"the goal .* outside the safe set"):
        plan_path(np.array([-0.55, 0.0]), manway.center_in_world, manway, rim)
    hole = manway.center_in_world
    tight = RimBarrier.from_tray(hole, manway.semi_axis_long * 1.02, 0.0)  # hugs the ellipse
    start, goal = hole + np.array([0.0, -0.30]), hole + np.array([0.0, 0.30])
    start, goal = (
        hole + np.array([-manway.semi_axis_short * 1.1, 0.0]),
        hole + np.array([manway.semi_axis_short * 1.1, 0.0]),
    )
    with pytest.raises(PathError, match="no path inside the safe set"):
        plan_path(start, goal, manway, tight)
