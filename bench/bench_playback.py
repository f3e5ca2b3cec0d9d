"""The transition controller's cost per tick: ``PlayTrajectory.tick`` (the sampler, the
stance and wheel retargeting, the joint PD and feed-forward) timed alone, every tick of
*down* and of *up* played through tray 0's manway in MuJoCo, started 2 cm behind, 2 cm to
the left of and 5 deg off the first knot (the start tolerance's corner, where every
correction works)."""

from __future__ import annotations

import math
import time

import numpy as np

import library
from models import RobotModel, default_column
from player.backends import MujocoBackend
from player.behaviours import PlayTrajectory
from player.messages import MotorCommand, RobotState
from player.runner import Runner
from player.trials import offset_configuration

OFFSET = (-0.02, 0.02, math.radians(5.0))  # (forward [m], left [m], yaw [rad])


class _TimedPlayback(PlayTrajectory):
    """``PlayTrajectory`` whose every ``tick`` is timed (perf_counter, into a list)."""

    def __init__(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003 - PlayTrajectory's
        super().__init__(*args, **kwargs)
        self.times: list[float] = []

    def tick(self, state: RobotState) -> MotorCommand | None:
        start = time.perf_counter()
        command = super().tick(state)
        self.times.append(time.perf_counter() - start)
        return command


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    robot, column = RobotModel(), default_column()
    figures: dict[str, dict] = {}
    for name in ("down", "up"):
        playback = _TimedPlayback(robot, column, library.load(name, column=column), 0)
        with MujocoBackend(column, robot) as backend:
            runner = Runner(backend, robot)
            q0, v0 = playback.initial_state()
            runner.adopt(backend.set_state(offset_configuration(q0, OFFSET), v0))
            result = runner.run(playback)
        times = np.array(playback.times[1:]) * 1e6  # the first tick warms the caches
        note = f"PlayTrajectory.tick of {name}, {times.size} ticks, start at the box's corner"
        if not result.ok:
            note += f" (the playback failed: {result.reason})"
        figures[f"playback_{name}_tick_p50"] = _figure(np.percentile(times, 50), "us", note)
        figures[f"playback_{name}_tick_p99"] = _figure(np.percentile(times, 99), "us", note)
    return figures
