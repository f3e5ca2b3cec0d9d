"""Closed loop phi_dot = nu (Euler, zero-order hold) on tray 0 of the default column."""

from __future__ import annotations

import numpy as np
import pytest

from models.column import default_column
from player.safety import SafetyFilter

PERIOD = 0.02  # [s] coarse Euler step of the 200-start run (alpha T = 0.02)
DURATION = 40.0  # [s]


def _sample_safe(f: SafetyFilter, rng: np.random.Generator, margin: float) -> np.ndarray:
    while True:
        p = f.rim.center_in_world + rng.uniform(-f.rim.radius, f.rim.radius, 2)
        if f.manway.value(p) >= margin and f.rim.value(p) >= margin * 0.1:
            return p


def _unfiltered_path_is_clear(f: SafetyFilter, start, goal, steps: int) -> bool:
    """Whether the box-clipped P controller alone keeps clear of both boundaries."""
    c = f.config
    gains = np.array([c.gain_x, c.gain_y])
    phi = np.array(start, dtype=float)
    for _ in range(steps):
        phi += PERIOD * np.clip(gains * (goal - phi), c.velocity_min, c.velocity_max)
        if f.manway.value(phi) < 0.15 or f.rim.value(phi) < 0.03:
            return False
    return True


def test_two_hundred_random_starts_stay_safe_and_reach_reachable_goals() -> None:
    column = default_column()
    f = SafetyFilter.from_column(column, 0, PERIOD)
    rng = np.random.default_rng(8)
    steps = int(DURATION / PERIOD)
    n_reachable = n_across = n_outside = 0
    for run in range(200):
        start = _sample_safe(f, rng, margin=0.0)
        kind = run % 3
        if kind == 0:  # anywhere safe
            goal = _sample_safe(f, rng, margin=0.05)
        elif kind == 1:  # across the manway from the start
            goal = 2.0 * f.manway.center_in_world - start + rng.normal(0.0, 0.05, 2)
            n_across += 1
        else:  # outside the tray
            angle = rng.uniform(-np.pi, np.pi)
            goal = (
                rng.uniform(0.95, 1.3)
                * column.tray_radius
                * np.array([np.cos(angle), np.sin(angle)])
            )
            n_outside += 1
        reachable = (
            f.manway.value(goal) > 0.15
            and f.rim.value(goal) > 0.03
            and _unfiltered_path_is_clear(f, start, goal, steps)
        )
        phi = start.copy()
        for _ in range(steps):
            result = f.solve(phi, goal)
            assert result.h1 >= 0.0 and result.h2 >= 0.0, (run, phi, goal)
            assert not result.relaxed
            phi[0] += PERIOD * result.velocity_x
            phi[1] += PERIOD * result.velocity_y
        assert f.manway.value(phi) >= 0.0 and f.rim.value(phi) >= 0.0
        if reachable:
            n_reachable += 1
            assert np.linalg.norm(phi - goal) < 1e-3, (run, start, goal, phi)
    assert n_reachable > 30 and n_across > 50 and n_outside > 50
    assert f.manway_relaxation_count == 0 and f.rim_relaxation_count == 0


def test_a_goal_across_the_manway_is_reached_through_a_side_waypoint() -> None:
    f = SafetyFilter.from_column(default_column(), 0, PERIOD)
    tip = f.manway.center_in_world + np.array([0.0, f.manway.semi_axis_long])
    waypoint = 0.5 * (tip + tip / np.linalg.norm(tip) * f.rim.radius)  # between ellipse and rim
    phi = np.array([-0.40, 0.0])
    for goal in (waypoint, np.array([0.62, 0.0])):
        for _ in range(int(DURATION / PERIOD)):
            result = f.solve(phi, goal)
            assert result.h1 >= 0.0 and result.h2 >= 0.0
            phi += PERIOD * result.velocity_in_world()
        assert np.linalg.norm(phi - goal) < 1e-3


@pytest.mark.parametrize("dt", [1e-3, 0.0])
def test_sampled_margin_keeps_h2_nonnegative_at_1_khz(dt: float) -> None:
    """Sliding along the rim at 1 kHz: the margin built from dt = 1 ms keeps h2 >= 0;
    without it (dt = 0, the continuous-time condition), Euler's curvature error
    (-T^2 |nu|^2 per step) pushes it slightly below 0."""
    f = SafetyFilter.from_column(default_column(), 0, dt)
    radius = f.rim.radius
    phi = radius * (1.0 - 1e-7) * np.array([np.cos(np.radians(200)), np.sin(np.radians(200))])
    goal = 1.5 * radius * np.array([np.cos(np.radians(230)), np.sin(np.radians(230))])
    lowest = np.inf
    for _ in range(8000):
        result = f.solve(phi, goal)
        lowest = min(lowest, result.h2)
        phi += 1e-3 * result.velocity_in_world()
    if dt > 0.0:
        assert lowest >= 0.0
    else:
        assert lowest < 0.0
