"""Speed of the whole-body controller: one tick (state -> IK -> QP -> torques) and its parts.

The robot, on the top tray in MuJoCo, shifts its body over a support triangle, lifts a foot
and puts it back (4- and 3-foot stances), while every tick is timed. In the same run, a
second pass of the same (deterministic) motion re-solves the QP of sampled ticks by cvxpy
(parameterised, DPP, Clarabel) and of every other tick by proxsuite in the paper's original
variables (qdd, tau, F), to compare with the form in the torques; the ratios use that pass's
own controller timings. The passes are separate because the comparison solves, run
between two ticks, evict the controller's data from the caches and inflate its timings
(by ~20-40 % at the median on the 2-core machine).
"""

from __future__ import annotations

import os
import time

import cvxpy as cp
import numpy as np
import pinocchio as pin
import proxsuite

from models.column import default_column
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.control import PARTS, ContactDynamics, WholeBodyController, WholeBodyReference

SAMPLES_CVXPY = 40  # ticks re-solved by cvxpy


def _smooth(t: float, duration: float) -> tuple[float, float, float]:
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0, 0.0
    x = t / duration
    return (
        10 * x**3 - 15 * x**4 + 6 * x**5,
        (30 * x**2 - 60 * x**3 + 30 * x**4) / duration,
        (60 * x - 180 * x**2 + 120 * x**3) / duration**2,
    )


def _references(state, feet0: np.ndarray, dt: float):
    """The shift-lift-land-back motion, one reference per tick."""
    start = state.q[:3].copy()
    yaw = pin.rpy.matrixToRpy(pin.Quaternion(state.q[3:7]).toRotationMatrix())[2]
    level = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    shift, lift = np.array([-0.03, -0.04, 0.0]), np.array([0.0, 0.0, 0.05])
    for k in range(int(round(4.0 / dt))):
        t = k * dt
        base = np.subtract(_smooth(t - 0.3, 1.0), _smooth(t - 3.0, 1.0))
        foot = np.subtract(_smooth(t - 1.6, 0.5), _smooth(t - 2.3, 0.5))
        feet, velocity, acceleration = feet0.copy(), np.zeros((4, 3)), np.zeros((4, 3))
        feet[0] += lift * foot[0]
        velocity[0], acceleration[0] = lift * foot[1], lift * foot[2]
        stance = np.array([not 1.6 <= t < 2.8, True, True, True])
        yield WholeBodyReference(
            start + shift * base[0],
            level,
            stance,
            feet,
            velocity,
            acceleration,
            shift * base[1],
            np.zeros(3),
            shift * base[2],
        )


class _CvxpyQP:
    """The same QP in the torques as a parameterised cvxpy problem (cost via a Cholesky factor)."""

    def __init__(self, n: int, n_in: int) -> None:
        self.x = cp.Variable(n)
        self.L, self.g = cp.Parameter((n, n)), cp.Parameter(n)
        self.C, self.lower, self.upper = (
            cp.Parameter((n_in, n)),
            cp.Parameter(n_in),
            cp.Parameter(n_in),
        )
        self.tau_max = cp.Parameter(n)
        cost = 0.5 * cp.sum_squares(self.L @ self.x) + self.g @ self.x
        self.problem = cp.Problem(
            cp.Minimize(cost),
            [
                cp.abs(self.x) <= self.tau_max,
                self.C @ self.x <= self.upper,
                self.C @ self.x >= self.lower,
            ],
        )

    def solve(self, p) -> np.ndarray:
        scale = 1.0 / float(np.max(np.diag(p.H)))  # Clarabel fails on H's ~1e8 scale
        self.L.value = np.linalg.cholesky(scale * p.H).T
        self.g.value = scale * p.g
        self.C.value, self.tau_max.value = p.C, p.tau_max
        self.lower.value = np.maximum(p.lower, -1e6)
        self.upper.value = np.minimum(p.upper, 1e6)
        self.problem.solve(solver=cp.CLARABEL)
        return p.X @ self.x.value + p.x0


class _FullFormQP:
    """proxsuite on the paper's variables (qdd, tau, F): dynamics as nv equality rows."""

    def __init__(self, controller: WholeBodyController) -> None:
        robot, qp = controller.robot, controller.qp
        self.nv, self.n_act = robot.nv, qp.n_act
        self.n = self.nv + self.n_act + 12
        self.n_eq = self.nv + 12
        self.n_in = self.n_act + 20
        self.S = robot.selection
        self.H, self.g = np.zeros((self.n, self.n)), np.zeros(self.n)
        self.A, self.b = np.zeros((self.n_eq, self.n)), np.zeros(self.n_eq)
        self.C = np.zeros((self.n_in, self.n))
        self.lower, self.upper = np.zeros(self.n_in), np.zeros(self.n_in)
        self.solvers: dict[int, proxsuite.proxqp.dense.QP] = {}

    def build(self, terms: ContactDynamics, controller: WholeBodyController) -> None:
        nv, na, qp, cfg = self.nv, self.n_act, controller.qp, controller.qp.config
        weights = qp.weights * cfg.weight_torque  # same weights as the controller's form
        stance = np.repeat(qp.problem.stance, 3)
        self.H[:] = 0.0
        self.H[np.arange(nv), np.arange(nv)] = 2 * weights[:nv]
        self.H[np.arange(nv, nv + na), np.arange(nv, nv + na)] = 2 * cfg.weight_torque
        self.H[np.arange(nv + na, self.n), np.arange(nv + na, self.n)] = 2 * weights[nv:]
        self.g[:] = 0.0
        self.g[:nv] = -2 * weights[:nv] * controller.qdd_desired
        self.A[:nv, :nv], self.A[:nv, nv : nv + na] = terms.M, -self.S.T
        self.A[:nv, nv + na :], self.b[:nv] = -terms.J.T, -terms.h
        self.A[nv:] = 0.0
        self.A[nv:, :nv] = np.where(stance[:, None], terms.J, 0.0)
        self.A[nv + np.flatnonzero(~stance), nv + na + np.flatnonzero(~stance)] = 1.0
        self.b[nv:] = np.where(stance, -terms.Jdot_v, 0.0)
        self.C[:] = 0.0
        self.C[np.arange(na), nv + np.arange(na)] = 1.0
        self.lower[:na], self.upper[:na] = -controller.tau_max, controller.tau_max
        self.C[na:, nv + na :] = qp.pyramid
        self.lower[na:], self.upper[na:] = qp.pyramid_lower, qp.pyramid_upper

    def solve(self, stance: np.ndarray) -> None:
        key = int(stance @ (1 << np.arange(4)))
        qp = self.solvers.get(key)
        args = (self.H, self.g, self.A, self.b, self.C, self.lower, self.upper)
        if qp is None:
            qp = self.solvers[key] = proxsuite.proxqp.dense.QP(self.n, self.n_eq, self.n_in)
            qp.settings.eps_abs, qp.settings.eps_rel = 1e-7, 0.0
            qp.settings.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
            qp.init(*args)
        else:
            qp.update(*args)
        qp.solve()
        self.x = qp.results.x


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def _start(robot: RobotModel, backend: MujocoBackend, friction: float):
    state = backend.reset().true_state
    controller = WholeBodyController(robot, friction, backend.dt)
    controller.reset(state)
    return state, controller


def run() -> dict[str, dict]:
    robot = RobotModel()
    column = default_column()
    backend = MujocoBackend(column, robot)
    state, controller = _start(robot, backend, column.friction)
    terms = ContactDynamics(robot)
    terms.update(state.q, state.v)
    references = list(_references(state, terms.position_feet_in_world.copy(), backend.dt))
    # Pass 1: the controller and the MuJoCo step alone, timed.
    ticks, cpu, parts, steps, iterations = [], [], [], [], []
    for reference in references:
        start, start_cpu = time.perf_counter(), time.thread_time()
        command = controller.compute(state, reference)
        ticks.append(time.perf_counter() - start)
        cpu.append(time.thread_time() - start_cpu)
        parts.append(controller.timings.copy())
        iterations.append(controller.solution.iterations)
        start = time.perf_counter()
        state = backend.step(command).true_state
        steps.append(time.perf_counter() - start)
    active_ticks = sum(1 for k in range(len(references)) if iterations[k] > 0)
    # Pass 2: the same motion again, with the comparison solves between the ticks.
    state, controller = _start(robot, backend, column.friction)
    full = _FullFormQP(controller)
    qp = controller.qp
    reference_cvxpy = _CvxpyQP(qp.n, qp.n_in)
    sample_every = len(references) // SAMPLES_CVXPY
    full_solve, cvxpy_solve, compared_solve = [], [], []
    force_error = full_force_error = 0.0
    for k, reference in enumerate(references):
        command = controller.compute(state, reference)
        compared_solve.append(controller.timings[PARTS.index("solve")])
        if k % sample_every == 0:
            start = time.perf_counter()
            x = reference_cvxpy.solve(qp.problem)
            cvxpy_solve.append(time.perf_counter() - start)
            force_error = max(force_error, float(np.abs(x[qp.nv :] - qp.x[qp.nv :]).max()))
        if k % 2 == 0:
            full.build(controller.terms, controller)
            start = time.perf_counter()
            full.solve(reference.stance)
            full_solve.append(time.perf_counter() - start)
            force_full = full.x[full.nv + full.n_act :]
            full_force_error = max(
                full_force_error, float(np.abs(force_full - qp.x[qp.nv :]).max())
            )
        state = backend.step(command).true_state
    ticks_us = np.array(ticks) * 1e6
    parts_us = np.array(parts) * 1e6
    qp_us = parts_us[:, PARTS.index("build")] + parts_us[:, PARTS.index("solve")]
    loop_us = ticks_us + np.array(steps) * 1e6
    cpu_us = np.array(cpu) * 1e6
    load = os.getloadavg()[0]
    results = {
        "control_tick_median": _figure(
            np.median(ticks_us), "us", "whole-body tick: state -> IK -> QP -> torques"
        ),
        "control_tick_p99": _figure(
            np.percentile(ticks_us, 99), "us", f"target <= 500 us; load average {load:.1f}"
        ),
        "control_tick_p90": _figure(np.percentile(ticks_us, 90), "us", "wall clock"),
        "control_tick_cpu_median": _figure(
            np.median(cpu_us), "us", "thread CPU time, immune to preemption by other processes"
        ),
        "control_tick_cpu_p99": _figure(np.percentile(cpu_us, 99), "us", "thread CPU time"),
        "control_loop_with_mujoco_p99": _figure(
            np.percentile(loop_us, 99), "us", "tick plus one MuJoCo step"
        ),
        "control_qp_p99": _figure(
            np.percentile(qp_us, 99), "us", "QP build + solve, target <= 200 us"
        ),
    }
    notes = {
        "ik": "leg IK: q^d, v^d, a^d",
        "terms": "pinocchio M, h, J, Jdot v",
        "build": "QP matrices update",
        "solve": "closed form, dual active set when a bound is active",
        "impedance": "Euler integration and impedance law",
    }
    for i, name in enumerate(PARTS):
        results[f"control_{name}_median"] = _figure(np.median(parts_us[:, i]), "us", notes[name])
        results[f"control_{name}_p99"] = _figure(
            np.percentile(parts_us[:, i], 99), "us", notes[name]
        )
    solve_us = np.array(compared_solve) * 1e6  # the comparison pass's own solves
    full_us = np.array(full_solve) * 1e6
    cvxpy_us = np.array(cvxpy_solve) * 1e6
    results.update(
        {
            "control_qp_full_form_solve_median": _figure(
                np.median(full_us), "us", "proxsuite on (qdd, tau, F), 51 variables, same run"
            ),
            "control_qp_full_form_solve_p99": _figure(np.percentile(full_us, 99), "us", ""),
            "control_qp_cvxpy_median": _figure(
                np.median(cvxpy_us), "us", "cvxpy (DPP, Clarabel) on the same QP"
            ),
            "control_qp_cvxpy_ratio": _figure(
                np.median(cvxpy_us) / np.median(solve_us),
                "x",
                "cvxpy median / controller's solve median, same pass",
            ),
            "control_qp_cvxpy_force_difference": _figure(
                force_error, "N", "largest foot-force difference vs cvxpy"
            ),
            "control_qp_solve_median_comparison_pass": _figure(
                np.median(solve_us), "us", "controller's QP solve in the comparison pass"
            ),
            "control_qp_full_form_force_difference": _figure(
                full_force_error, "N", "largest foot-force difference vs the full form"
            ),
            "control_qp_active_set_ticks": _figure(
                active_ticks, "count", f"ticks with an active bound, of {len(references)}"
            ),
        }
    )
    return results


if __name__ == "__main__":
    for key, figure in run().items():
        print(f"{key:<40} {figure['value']:>10.4g} {figure['unit']:<6} {figure['note']}")
