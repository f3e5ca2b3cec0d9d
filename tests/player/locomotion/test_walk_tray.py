"""Closed loop in MuJoCo: walk the top tray past the manway to the transition-ready spot.

The whole locomotion stack runs at 1 kHz in the runner: CBF filter -> footstep planner ->
IK -> inverse-dynamics QP -> joint impedance (on the motor drivers) -> MuJoCo.
"""

import math
import tomllib

import numpy as np
import pinocchio as pin
import pytest

from models.column import DEFAULT_COLUMN_FILE, column_from_dict, default_column
from models.robot_model import RobotModel, base_roll_pitch
from player.backends import MujocoBackend
from player.behaviours import WalkTo
from player.gait import FootstepPlannerConfig
from player.locomotion import LocomotionStack, default_route
from player.runner import Runner
from player.safety import ManwayBarrier, RimBarrier

WAYPOINT_TOLERANCE = 0.05  # [m]
MANWAY_BUFFER = FootstepPlannerConfig().manway_buffer  # [m] footholds outside the manway box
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


def _outside_box_and_on_plate(column, xy) -> float:
    """[m] how far ``xy`` (world) is outside the manway box of tray 0 and inside its plate's
    rim; negative when inside the box or beyond the rim."""
    outside = column.distance_outside_manway(0, xy)
    inside_rim = column.tray_radius - float(np.linalg.norm(np.asarray(xy) - column.center))
    return min(outside, inside_rim)


@pytest.mark.slow
@pytest.mark.parametrize(
    "make_column", [default_column, rotated_column], ids=["default", "rotated_manway"]
)
def test_walks_waypoints_safely(make_column):
    column = make_column()
    robot = RobotModel()
    errors, footholds, landed = [], [], []
    worst = {
        "h1": math.inf,
        "h2": math.inf,
        "h1_measured": math.inf,
        "h2_measured": math.inf,
        "corner_margin": math.inf,
        "tilt": 0.0,
        "deviation": 0.0,
    }
    plans = []

    with MujocoBackend(column, robot) as backend:
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        walker = stack.walker
        # The paper's barriers on the true geometry (the filter's are grown by the bound).
        config = walker.filter.config
        manway = ManwayBarrier.from_vertices(
            column.manway_vertices_in_world(0),
            config.manway_margin_long,
            config.manway_margin_short,
        )
        rim = RimBarrier.from_tray(column.center, column.tray_radius, config.base_rim_margin)
        trunk = backend.model.geom_size[backend.model.geom("trunk_geom0").id]  # half sizes
        footprint = np.array(
            [[sx * trunk[0], sy * trunk[1], 0.0] for sx in (-1, 1) for sy in (-1, 1)]
        )

        def check(state, _command):
            result = walker.last_filter
            worst["h1"] = min(worst["h1"], result.h1)
            worst["h2"] = min(worst["h2"], result.h2)
            base = state.q[:2]  # where the robot really is (MuJoCo's base)
            worst["deviation"] = max(worst["deviation"], float(np.hypot(*(base - walker.phi))))
            worst["h1_measured"] = min(worst["h1_measured"], manway.value(base))
            worst["h2_measured"] = min(worst["h2_measured"], rim.value(base))
            rotation = pin.Quaternion(state.q[3:7]).toRotationMatrix()
            for corner in state.q[:3] + footprint @ rotation.T:
                worst["corner_margin"] = min(
                    worst["corner_margin"], _outside_box_and_on_plate(column, corner[:2])
                )
            plan = walker.last_plan
            if plan is not None and (not plans or plan is not plans[-1]):
                plans.append(plan)
                footholds.append(plan.target_foot_in_world[:2].copy())
                landed.extend(walker.footholds[:, :2].copy())
            assert state.q[2] - column.trays[0].height > 0.2, "the base fell"
            worst["tilt"] = max(worst["tilt"], *map(abs, base_roll_pitch(state.q)))

        runner = Runner(backend, robot, on_tick=check)
        runner.reset()
        max_tau_ratio = 0.0
        for goal in default_route(column, 0):
            result = runner.run(WalkTo(stack, goal, TIME_PER_WAYPOINT))
            assert result.ok, result.reason
            max_tau_ratio = max(max_tau_ratio, result.max_torque_ratio)
            errors.append(float(np.linalg.norm(result.state.q[:2] - goal)))

    print(f"worst on the measured robot: {worst}; sway clamps {walker.sway_clamps}")
    assert max(errors) < WAYPOINT_TOLERANCE, errors
    assert worst["h1"] >= 0.0 and worst["h2"] >= 0.0, worst  # the filter's own point
    assert worst["h1_measured"] >= 0.0 and worst["h2_measured"] >= 0.0, worst  # the robot
    assert worst["corner_margin"] >= 0.0, worst
    # The bound the filter was tightened by holds (the sway is clamped to its limit: counted
    # in walker.sway_clamps, 1 on each route; the tracking part is what is measured here).
    assert worst["deviation"] <= walker.config.base_deviation, worst
    assert worst["tilt"] < 0.2
    assert max_tau_ratio <= 1.0  # demanded torque, before the drivers' clip
    assert len(footholds) > 20
    for xy in footholds:  # planned: the buffer exactly
        assert column.is_on_plate(0, xy, margin=MANWAY_BUFFER - 1e-6), xy
    for xy in landed:  # where the feet really stood: within LANDING_ERROR of the plan
        assert column.is_on_plate(0, xy, margin=MANWAY_BUFFER - LANDING_ERROR), xy
