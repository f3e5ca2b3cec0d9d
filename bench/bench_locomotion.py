"""Speed of the whole locomotion tick while walking: filter + gait (walker), whole-body
controller (IK, QP, impedance) and the MuJoCo step, over 6 s of walking on the top tray."""

from __future__ import annotations

import os
import time

import numpy as np

from models.column import default_column
from models.robot_model import RobotModel
from player.locomotion import LocomotionStack, default_route

SECONDS = 6.0  # [s] simulated walking timed


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    column = default_column()
    robot = RobotModel()
    stack = LocomotionStack.create(column, robot)
    backend, walker, controller, state = stack.backend, stack.walker, stack.controller, stack.state
    goal = default_route(column, 0)[0]
    n = int(SECONDS / backend.dt)
    gait, control, step = np.empty(n), np.empty(n), np.empty(n)
    clock = time.perf_counter
    for k in range(n):
        t0 = clock()
        reference = walker.update(state, goal)
        t1 = clock()
        tau = controller.compute(state, reference)
        t2 = clock()
        state = backend.step(tau)
        t3 = clock()
        gait[k], control[k], step[k] = t1 - t0, t2 - t1, t3 - t2
    total = (gait + control + step) * 1e6
    load = os.getloadavg()[0]
    note = f"walking on tray 0, {n} ticks, load average {load:.1f} on {os.cpu_count()} cores"
    out = {}
    for name, samples in (
        ("walker", gait * 1e6),
        ("controller", control * 1e6),
        ("mujoco_step", step * 1e6),
        ("total", total),
    ):
        out[f"locomotion_tick_{name}_median"] = _figure(np.median(samples), "us", note)
        out[f"locomotion_tick_{name}_p99"] = _figure(np.percentile(samples, 99), "us", note)
    out["locomotion_realtime_factor"] = _figure(
        1e6 * backend.dt / np.mean(total), "x", "simulated time over wall time, whole loop"
    )
    return out
