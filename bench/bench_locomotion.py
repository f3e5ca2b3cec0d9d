"""Speed of the whole locomotion tick while walking: filter + gait (walker), whole-body
controller (IK, QP, impedance) and the MuJoCo step, over 6 s of walking on the top tray.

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
from player.control import PARTS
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
    gait, control, step, cpu = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    parts = np.empty((n, len(PARTS)))
    clock, cpu_clock = time.perf_counter, time.thread_time
    for k in range(n):
        c0 = cpu_clock()
        t0 = clock()
        reference = walker.update(state, goal)
        t1 = clock()
        tau = controller.compute(state, reference)
        t2 = clock()
        state = backend.step(tau)
        t3 = clock()
        cpu[k] = cpu_clock() - c0
        gait[k], control[k], step[k] = t1 - t0, t2 - t1, t3 - t2
        parts[k] = controller.timings
    total = gait + control + step  # [s]
    load = os.getloadavg()[0]
    note = f"walking on tray 0, {n} ticks, load average {load:.1f} on {os.cpu_count()} cores"
    qp = parts[:, PARTS.index("build")] + parts[:, PARTS.index("solve")]
    out = {}
    for name, samples, what in (
        ("walker", gait, "safety filter and gait"),
        ("controller", control, "whole-body controller"),
        ("mujoco_step", step, "MuJoCo step and state read-out"),
        ("total", total, "walker + controller + MuJoCo step, target p99 <= 500 us"),
        ("total_cpu", cpu, "the same in thread CPU time (no preemption)"),
        *((f"controller_{part}", parts[:, i], part) for i, part in enumerate(PARTS)),
        ("controller_qp", qp, "QP build + solve, target p99 <= 200 us"),
    ):
        samples_us = samples * 1e6
        out[f"locomotion_tick_{name}_median"] = _figure(np.median(samples_us), "us", what)
        out[f"locomotion_tick_{name}_p99"] = _figure(
            np.percentile(samples_us, 99), "us", f"{what}; {note}"
        )
    out["locomotion_realtime_factor"] = _figure(
        backend.dt / np.mean(total), "x", "simulated time over wall time, whole loop"
    )
    return out
