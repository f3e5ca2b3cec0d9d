"""Speed of the CBF safety filter (closed form) against cvxpy on the same problems, and of
the gait's per-phase planner and per-tick swing sample."""

from __future__ import annotations

import time

import cvxpy as cp
import numpy as np

from models.column import default_column
from models.mujoco_scene import TIMESTEP as CONTROL_PERIOD  # [s] the backend's dt
from models.robot_model import RobotModel
from player.gait import FootstepPlanner
from player.safety import SafetyFilter

N_FILTER = 10_000  # closed-form calls timed
N_CVXPY = 300  # cvxpy re-solves timed (each ~1 ms)


def _states(f: SafetyFilter, rng: np.random.Generator, n: int) -> list[tuple]:
    """Safe base positions (some near the boundaries) and goals anywhere (lists of floats)."""
    out = []
    while len(out) < n:
        phi = rng.uniform(-f.rim.radius, f.rim.radius, 2)
        if f.manway.value(phi) >= 0.0 and f.rim.value(phi) >= 0.0:
            out.append(((float(phi[0]), float(phi[1])), tuple(rng.uniform(-1.2, 1.2, 2))))
    return out


def _percentiles(samples_ns: np.ndarray) -> tuple[float, float]:
    return float(np.median(samples_ns) / 1e3), float(np.percentile(samples_ns, 99) / 1e3)


def _cvxpy_problem(f: SafetyFilter):
    c = f.config
    nu = cp.Variable(2)
    k, G, b = cp.Parameter(2), cp.Parameter((2, 2)), cp.Parameter(2)
    constraints = [G @ nu >= b, nu >= np.array(c.velocity_min), nu <= np.array(c.velocity_max)]
    return cp.Problem(cp.Minimize(cp.sum_squares(nu - k)), constraints), nu, k, G, b


def run() -> dict[str, dict]:
    f = SafetyFilter.from_column(default_column(), 0, CONTROL_PERIOD)
    c = f.config
    rng = np.random.default_rng(0)
    states = _states(f, rng, N_FILTER)
    for phi, goal in states[:1000]:  # warm up
        f.solve(phi, goal)
    samples = np.empty(N_FILTER)
    active = 0
    for i, (phi, goal) in enumerate(states):
        start = time.perf_counter_ns()
        result = f.solve(phi, goal)
        samples[i] = time.perf_counter_ns() - start
        active += result.manway_active or result.rim_active
    filter_median, filter_p99 = _percentiles(samples)

    problem, nu, k, G, b = _cvxpy_problem(f)
    cvxpy_samples = np.empty(N_CVXPY)
    worst_error = 0.0
    for i, (phi, goal) in enumerate(states[:N_CVXPY]):
        p = np.array(phi)
        start = time.perf_counter_ns()
        k.value = np.array([c.gain_x, c.gain_y]) * (np.array(goal) - p)
        G.value = np.array([f.manway.gradient(p), f.rim.gradient(p)])
        b.value = np.array(
            [
                -c.alpha_manway * f.manway.value(p),
                -c.alpha_rim * (f.rim.value(p) - f.rim_sampling_margin),
            ]
        )
        problem.solve(solver=cp.CLARABEL)
        cvxpy_samples[i] = time.perf_counter_ns() - start
        result = f.solve(phi, goal)
        worst_error = max(worst_error, float(np.max(np.abs(nu.value - result.velocity_in_world()))))
    cvxpy_median, cvxpy_p99 = _percentiles(cvxpy_samples)

    planner = FootstepPlanner.from_column(default_column(), 0, RobotModel())
    feet = np.array(
        [[-0.22, 0.13, 1.14], [-0.22, -0.13, 1.14], [-0.58, 0.13, 1.14], [-0.58, -0.13, 1.14]]
    )
    base, velocity = np.array([-0.4, 0.0, 1.39]), np.array([0.05, 0.0])
    plan_samples = np.empty(500)
    for i in range(plan_samples.size):
        start = time.perf_counter_ns()
        plan = planner.next_footstep(feet, base, 0.0, velocity)
        plan_samples[i] = time.perf_counter_ns() - start
    swing = plan.swing
    swing_samples = np.empty(N_FILTER)
    times = np.linspace(0.0, swing.duration, N_FILTER).tolist()
    for i, t in enumerate(times):
        start = time.perf_counter_ns()
        swing.sample(t)
        swing_samples[i] = time.perf_counter_ns() - start
    plan_median, plan_p99 = _percentiles(plan_samples)
    swing_median, swing_p99 = _percentiles(swing_samples)

    def figure(value: float, unit: str, note: str) -> dict:
        return {"value": value, "unit": unit, "note": note}

    share = f"{active / N_FILTER:.0%} of calls with a CBF binding"
    return {
        "safety_filter_median": figure(filter_median, "us", f"closed form, {share}"),
        "safety_filter_p99": figure(filter_p99, "us", "99th percentile (target 5 us)"),
        "safety_filter_cvxpy_median": figure(
            cvxpy_median, "us", "cvxpy (Clarabel) re-solve of the same parameterised QP"
        ),
        "safety_filter_cvxpy_p99": figure(cvxpy_p99, "us", "99th percentile of the same"),
        "safety_filter_cvxpy_ratio": figure(
            cvxpy_median / filter_median, "x", "cvxpy median / closed-form median, same run"
        ),
        "safety_filter_cvxpy_max_difference": figure(
            worst_error, "m/s", "largest |nu_closed_form - nu_cvxpy| over the cvxpy calls"
        ),
        "footstep_plan_median": figure(plan_median, "us", "next_footstep, once per phase"),
        "footstep_plan_p99": figure(plan_p99, "us", "99th percentile of the same"),
        "swing_sample_median": figure(swing_median, "us", "SwingTrajectory.sample, per tick"),
        "swing_sample_p99": figure(swing_p99, "us", "99th percentile of the same"),
    }
