"""The state estimator on the walking robot: its cost per tick and its drift.

The MuJoCo backend withholds the truth and adds the IMU's noise
(``MujocoBackendConfig(measured_only=True)``); the walker runs on
:class:`~player.estimation.EstimatedStateSource`, told the gait's stance, over tray 0's
first route waypoint and back (no manway fix), and the estimate is compared with the
simulator's truth at the end. Quote the times beside this run's ``mujoco_step_median``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from models.column import default_column
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw
from player.backends import MujocoBackend, MujocoBackendConfig
from player.behaviours import WalkTo
from player.estimation import EstimatedStateSource, StartPose
from player.locomotion import LocomotionStack, default_route
from player.runner import Runner


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


class _TimedSource(EstimatedStateSource):
    """The estimator, each update timed."""

    def __init__(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003
        super().__init__(*args, **kwargs)
        self.times: list[float] = []

    def update(self, measurement):  # noqa: ANN001, ANN201
        start = time.perf_counter()
        state = super().update(measurement)
        self.times.append(time.perf_counter() - start)
        return state


def run() -> dict[str, dict]:
    column = default_column()
    robot = RobotModel()
    x, y, yaw = column.robot_start
    plate = column.trays[0].height
    config = MujocoBackendConfig(measured_only=True)
    with MujocoBackend(column, robot, config) as backend:
        source = _TimedSource(robot, StartPose(x, y, yaw, plate))
        runner = Runner(backend, robot, source)
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        plan = source.plan

        def contacts(_state, _command) -> None:
            np.copyto(plan.stance, stack.walker.stance)

        runner.on_tick = contacts
        q0 = robot.standing_configuration(x=x, y=y, yaw=yaw, ground_height=plate)
        runner.adopt(backend.set_state(q0, np.zeros(robot.nv)))
        start = np.array([x, y])
        walked = 0.0
        for goal in (default_route(column, 0)[0], start):
            here = runner.state.q[:2].copy()
            result = runner.run(WalkTo(stack, goal, time_budget=60.0))
            if not result.ok:
                raise RuntimeError(f"the walk on the estimator failed: {result.reason}")
            walked += float(np.hypot(*(result.state.q[:2] - here)))
        belief, truth = runner.state.q, backend.true_state().q
        sim_time = runner.state.time
    us = np.array(source.times) * 1e6
    error = float(np.hypot(*(belief[:2] - truth[:2])))
    yaw_error = math.remainder(yaw_from_xyzw(belief[3:7]) - yaw_from_xyzw(truth[3:7]), math.tau)
    note = f"EstimatedStateSource.update while walking, {us.size} ticks"
    return {
        "estimator_update_median": _figure(np.median(us), "us", note),
        "estimator_update_p99": _figure(np.percentile(us, 99), "us", note),
        "estimator_drift_position": _figure(
            100 * error / walked,
            "% of distance",
            f"horizontal error after {walked:.2f} m walked in {sim_time:.0f} s, no manway fix",
        ),
        "estimator_drift_yaw": _figure(
            math.degrees(abs(yaw_error)) / (sim_time / 60.0),
            "deg/min",
            "heading error over the same walk (the IMU's drift, seed 0)",
        ),
    }
