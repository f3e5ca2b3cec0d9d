"""Speed of the whole locomotion tick while walking, in the runner users run: the walk
behaviour (safety filter + gait, whole-body controller: IK, QP, impedance), the MuJoCo
backend's step and the state read-out, over 6 s of walking on the top tray.

Wall-clock figures include preemption by other processes on a shared machine; the thread
CPU time of the whole tick does not. The garbage collector runs no collection during the
loop (the tick frees what it allocates), so ``gc`` plays no part in the tail.
"""

from __future__ import annotations

import os
import time

import numpy as np

from models.column import default_column
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.behaviours import WalkTo
from player.control import PARTS
from player.locomotion import LocomotionStack, default_route
from player.runner import Runner

SECONDS = 6.0  # [s] simulated walking timed


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    column = default_column()
    robot = RobotModel()
    with MujocoBackend(column, robot) as backend:
        n = int(SECONDS / backend.dt)
        tick, command, cpu = np.empty(n), np.empty(n), np.empty(n)
        controller_time = np.empty(n)
        parts = np.empty((n, len(PARTS)))
        count = [0]
        cpu_clock = time.thread_time
        last_cpu = [0.0]
        stack = LocomotionStack.create(column, robot, 0, backend.dt)

        def record(_state, _command) -> None:
            k = count[0]
            now = cpu_clock()
            if k < n:
                tick[k], command[k] = runner.last_tick_time, runner.last_command_time
                parts[k] = stack.controller.timings
                controller_time[k] = parts[k].sum()
                cpu[k] = now - last_cpu[0]  # includes this callback's few microseconds
            count[0] = k + 1
            last_cpu[0] = cpu_clock()

        runner = Runner(backend, robot, on_tick=record)
        runner.reset()
        goal = default_route(column, 0)[0]
        last_cpu[0] = cpu_clock()
        runner.run(WalkTo(stack, goal, time_budget=SECONDS))  # times out: walking throughout
    step = tick - command  # [s] backend step + state source
    walker = command - controller_time
    load = os.getloadavg()[0]
    note = (
        f"walking on tray 0 in the runner, {n} ticks, load average {load:.1f} on "
        f"{os.cpu_count()} cores"
    )
    qp = parts[:, PARTS.index("build")] + parts[:, PARTS.index("solve")]
    out = {}
    for name, samples, what in (
        ("walker", walker, "safety filter and gait"),
        ("controller", controller_time, "whole-body controller"),
        ("mujoco_step", step, "MuJoCo backend step (drivers' PD, physics) and measurement"),
        ("total", tick, "the runner's whole tick, target p99 <= 500 us"),
        ("total_cpu", cpu, "thread CPU time per tick (no preemption), runner overhead included"),
        *((f"controller_{part}", parts[:, i], part) for i, part in enumerate(PARTS)),
        ("controller_qp", qp, "QP build + solve, target p99 <= 200 us"),
    ):
        samples_us = samples * 1e6
        out[f"locomotion_tick_{name}_median"] = _figure(np.median(samples_us), "us", what)
        out[f"locomotion_tick_{name}_p99"] = _figure(
            np.percentile(samples_us, 99), "us", f"{what}; {note}"
        )
    out["locomotion_realtime_factor"] = _figure(
        backend.dt / np.mean(tick), "x", "simulated time over wall time, whole loop"
    )
    return out
