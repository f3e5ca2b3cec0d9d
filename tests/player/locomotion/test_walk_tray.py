"""Closed loop in MuJoCo: walk the top tray past the manway to the transition-ready spot.

The whole locomotion stack runs at 1 kHz: CBF filter -> footstep planner -> IK ->
inverse-dynamics QP -> joint impedance -> MuJoCo.
"""

import math
import tomllib

import numpy as np
import pytest

from models.column import DEFAULT_COLUMN_FILE, column_from_dict, default_column
from models.robot_model import RobotModel, base_roll_pitch
from player.locomotion import LocomotionStack, default_route

WAYPOINT_TOLERANCE = 0.05  # [m]
MANWAY_BUFFER = 0.05  # [m] footholds stay this far outside the manway box
LANDING_ERROR = 0.015  # [m] allowed distance of a landed foot from its planned foothold
TIME_PER_WAYPOINT = 90.0  # [s] simulated time allowed for each leg of the route


def rotated_column():
    """The default column with the top manway turned 90 deg about the axis (long side along
    x, 10 in off-axis in y) and the robot facing it from the -y side."""
    raw = tomllib.loads(DEFAULT_COLUMN_FILE.read_text())
    raw["trays"][0]["manway_center"] = ["0 in", "10 in"]
    raw["trays"][0]["manway_yaw"] = "0 deg"
    raw["robot_start"] = ["0 in", "-22 in", "90 deg"]
    return column_from_dict(raw, "rotated default column")


@pytest.mark.slow
@pytest.mark.parametrize(
    "make_column", [default_column, rotated_column], ids=["default", "rotated_manway"]
)
def test_walks_waypoints_safely(make_column):
    column = make_column()
    robot = RobotModel()
    stack = LocomotionStack.create(column, robot)
    backend, walker, controller, state = stack.backend, stack.walker, stack.controller, stack.state

    errors, footholds, landed = [], [], []
    worst_h1 = worst_h2 = math.inf
    worst_tilt = 0.0
    max_tau_ratio = 0.0
    plan = None
    for goal in default_route(column, 0):
        for _ in range(int(TIME_PER_WAYPOINT / backend.dt)):
            reference = walker.update(state, goal)
            worst_h1 = min(worst_h1, walker.last_filter.h1)
            worst_h2 = min(worst_h2, walker.last_filter.h2)
            if walker.last_plan is not None and walker.last_plan is not plan:
                plan = walker.last_plan
                footholds.append(plan.target_foot_in_world[:2].copy())
                landed.extend(walker.footholds[:, :2].copy())
            tau = controller.compute(state, reference)
            max_tau_ratio = max(max_tau_ratio, float(np.max(np.abs(tau) / robot.tau_max)))
            state = backend.step(tau)
            assert state.q[2] - column.trays[0].height > 0.2, "the base fell"
            worst_tilt = max(worst_tilt, *map(abs, base_roll_pitch(state.q)))
            if walker.standing and np.linalg.norm(walker.phi - goal) < 0.01:
                break
        errors.append(float(np.linalg.norm(state.q[:2] - goal)))

    assert max(errors) < WAYPOINT_TOLERANCE, errors
    assert worst_h1 >= 0.0 and worst_h2 >= 0.0, (worst_h1, worst_h2)
    assert worst_tilt < 0.2
    assert max_tau_ratio <= 1.0 + 1e-9
    assert len(footholds) > 20
    for xy in footholds:  # planned: the 5 cm buffer exactly
        assert column.is_on_plate(0, xy, margin=MANWAY_BUFFER - 1e-6), xy
    for xy in landed:  # where the feet really stood: within LANDING_ERROR of the plan
        assert column.is_on_plate(0, xy, margin=MANWAY_BUFFER - LANDING_ERROR), xy
