"""Safety on the measured robot over the whole default route of tray 0, in the runner.

The figures are the worst values, over every tick, of the paper's barriers h1 (manway
ellipse) and h2 (rim circle) built from the true geometry and evaluated at the measured
base (MuJoCo's), of the distance from the filter's point phi to that base (the bound the
filter is tightened by is ``WalkerConfig.base_deviation``), and of the demanded torque
before the drivers' clip; and the route's simulated and wall time.
"""

from __future__ import annotations

import math
import time

import numpy as np

from models.column import default_column
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.behaviours import WalkTo
from player.locomotion import LocomotionStack, default_route
from player.runner import Runner
from player.safety import ManwayBarrier, RimBarrier


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    column, robot = default_column(), RobotModel()
    worst = {"h1": math.inf, "h2": math.inf, "deviation": 0.0, "torque": 0.0}
    start = time.perf_counter()
    with MujocoBackend(column, robot) as backend:
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        walker, config = stack.walker, stack.walker.filter.config
        manway = ManwayBarrier.from_vertices(
            column.manway_vertices_in_world(0),
            config.manway_margin_long,
            config.manway_margin_short,
        )
        rim = RimBarrier.from_tray(column.center, column.tray_radius, config.base_rim_margin)

        def measure(state, _command) -> None:
            base = state.q[:2]
            worst["h1"] = min(worst["h1"], manway.value(base))
            worst["h2"] = min(worst["h2"], rim.value(base))
            worst["deviation"] = max(worst["deviation"], float(np.hypot(*(base - walker.phi))))

        runner = Runner(backend, robot, on_tick=measure)
        state = runner.reset()
        ok = True
        for goal in default_route(column, 0):
            result = runner.run(WalkTo(stack, goal, 90.0))
            ok &= result.ok
            worst["torque"] = max(worst["torque"], result.max_torque_ratio)
        assert runner.state is not None
        simulated = runner.state.time - state.time
    wall = time.perf_counter() - start
    note = "default route of tray 0, every tick, paper's barriers on the true geometry"
    return {
        "walk_route_min_h1_measured": _figure(worst["h1"], "-", f"{note}; must be >= 0"),
        "walk_route_min_h2_measured": _figure(worst["h2"], "m^2", f"{note}; must be >= 0"),
        "walk_route_max_base_deviation": _figure(
            worst["deviation"],
            "m",
            f"|measured base - phi|; the filter assumes <= {walker.config.base_deviation} m",
        ),
        "walk_route_max_torque_ratio": _figure(
            worst["torque"], "-", "demanded |tau| / tau_max before the drivers' clip"
        ),
        "walk_route_reached": _figure(float(ok), "bool", "every waypoint reached in time"),
        "walk_route_simulated_time": _figure(simulated, "s", "robot time of the route"),
        "walk_route_wall_time": _figure(wall, "s", "wall time, set-up included"),
    }
