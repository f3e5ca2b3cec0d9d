"""The filter on the default column: CBF conditions, feasibility, cvxpy, switches, config."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from models.column import default_column
from player.safety import SafetyFilter, SafetyFilterConfig, SafetyFilterError
from tests.player.safety.reference_qp import hierarchical_qp, jointly_feasible

DT = 1e-3  # [s] control period of these tests (1 kHz)


@pytest.fixture(scope="module")
def column():
    return default_column()


def _conditions(f: SafetyFilter, phi: np.ndarray):
    """(G, b) of the enforced conditions G nu >= b, from the barrier objects (numpy)."""
    c = f.config
    rows, offsets = [], []
    if f.enabled[0]:
        rows.append(f.manway.gradient(phi))
        offsets.append(-c.alpha_manway * f.manway.value(phi))
    if f.enabled[1]:
        rows.append(f.rim.gradient(phi))
        offsets.append(-c.alpha_rim * (f.rim.value(phi) - f.rim_sampling_margin))
    return np.array(rows).reshape(-1, 2), np.array(offsets)


@pytest.mark.parametrize("dt", [0.0, DT])
def test_random_states_satisfy_both_conditions_whenever_jointly_feasible(column, dt: float) -> None:
    config = SafetyFilterConfig()
    f = SafetyFilter.from_column(column, 0, dt, config)
    lo, hi = np.array(config.velocity_min), np.array(config.velocity_max)
    rng = np.random.default_rng(6)
    n_feasible = n_infeasible = 0
    for _ in range(2000):
        phi, goal = rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.2, 1.2, 2)
        result = f.solve(phi, goal)
        nu = result.velocity_in_world()
        assert result.h1 == pytest.approx(f.manway.value(phi), abs=1e-12)
        assert result.h2 == pytest.approx(f.rim.value(phi), abs=1e-12)
        assert np.all(nu >= lo) and np.all(nu <= hi)
        G, b = _conditions(f, phi)
        if jointly_feasible(G, b, lo, hi):
            n_feasible += 1
            assert not result.relaxed
            assert np.all(G @ nu >= b - 1e-9)
        else:
            n_infeasible += 1
            assert result.relaxed or np.all(G @ nu >= b - 1e-9)  # a tie within 1e-9
            if result.manway_relaxed is False:
                assert G[0] @ nu >= b[0] - 1e-9  # the higher priority holds
    assert n_feasible > 700 and n_infeasible > 30


def test_matches_cvxpy(column) -> None:
    f = SafetyFilter.from_column(column, 0, DT)
    config = f.config
    lo, hi = np.array(config.velocity_min), np.array(config.velocity_max)
    gains = np.array([config.gain_x, config.gain_y])
    rng = np.random.default_rng(7)
    for _ in range(150):
        phi, goal = rng.uniform(-0.9, 0.9, 2), rng.uniform(-1.2, 1.2, 2)
        result = f.solve(phi, goal)
        G, b = _conditions(f, phi)
        reference = hierarchical_qp(gains * (goal - phi), G, b, lo, hi)
        tolerance = 1e-5 if result.relaxed else 1e-6
        np.testing.assert_allclose(result.velocity_in_world(), reference, atol=tolerance)


def test_inactive_far_from_both_boundaries_returns_the_clipped_reference(column) -> None:
    f = SafetyFilter.from_column(column, 0, DT)
    result = f.solve(np.array([-0.45, -0.05]), np.array([-0.40, -0.10]))
    assert (result.velocity_x, result.velocity_y) == pytest.approx((0.025, -0.025))
    assert not (result.manway_active or result.rim_active or result.relaxed)
    result = f.solve(np.array([-0.45, -0.05]), np.array([-0.45, 0.5]))
    assert (result.velocity_x, result.velocity_y) == pytest.approx((0.0, 0.1))


def test_switching_a_barrier_off_removes_its_condition(column) -> None:
    f = SafetyFilter.from_column(column, 0, DT)
    phi, goal = np.array([-0.12, 0.0]), np.array([0.25, 0.0])  # heading into the manway
    on = f.solve(phi, goal)
    assert on.manway_active and on.velocity_x < 0.1
    f.enable(manway=False, rim=True)
    off = f.solve(phi, goal)
    assert off.velocity_x == pytest.approx(0.1) and not off.manway_active
    assert off.h1 == pytest.approx(on.h1)  # still reported


def test_relaxation_is_flagged_counted_and_keeps_h1(column) -> None:
    config = SafetyFilterConfig(velocity_min=(-0.01, -0.01), velocity_max=(0.01, 0.01))
    f = SafetyFilter.from_column(column, 0, DT, config)
    phi = f.manway.center_in_world + np.array([0.1, 0.05])  # inside the ellipse
    result = f.solve(phi, phi + 1.0)
    assert result.manway_relaxed and f.manway_relaxation_count == 1
    # h1's violation is least: the command is the box corner that most increases h1
    np.testing.assert_allclose(result.velocity_in_world(), [0.01, 0.01])
    result = f.solve(np.array([-0.3, 0.0]), np.array([-0.3, 0.1]))
    assert not result.relaxed and f.manway_relaxation_count == 1 and f.solve_count == 2


def test_perception_update_refits_h1(column) -> None:
    f = SafetyFilter.from_column(column, 0, DT)
    moved = column.manway_vertices_in_world(0) + [0.05, 0.0]
    f.set_manway_vertices(moved)
    np.testing.assert_allclose(f.manway.center_in_world, moved.mean(axis=0))
    phi = np.array([-0.1, 0.0])
    assert f.solve(phi, phi).h1 == pytest.approx(f.manway.value(phi))


@pytest.mark.parametrize(
    "change",
    [
        {"gain_x": 0.0},
        {"alpha_rim": -1.0},
        {"velocity_min": (0.1, -0.1)},
        {"base_rim_margin": float("nan")},
        {"manway_margin_short": -0.01},
        {"enable_rim": 1},
    ],
)
def test_bad_config_names_the_field(change: dict) -> None:
    name = next(iter(change))
    with pytest.raises(SafetyFilterError, match=name):
        dataclasses.replace(SafetyFilterConfig(), **change)


def test_sampling_margin_comes_from_dt(column) -> None:
    config = SafetyFilterConfig(velocity_min=(-0.1, -0.2), velocity_max=(0.3, 0.1), alpha_rim=0.5)
    for dt in (0.0, DT, 0.02):
        f = SafetyFilter.from_column(column, 0, dt, config)
        assert f.dt == dt
        assert f.rim_sampling_margin == pytest.approx(dt * (0.3**2 + 0.2**2) / 0.5, rel=1e-15)


@pytest.mark.parametrize("dt", [2.0, -1e-3, float("nan"), float("inf"), True])
def test_bad_dt_is_rejected_by_name(column, dt) -> None:
    with pytest.raises(SafetyFilterError, match="dt"):
        SafetyFilter.from_column(column, 0, dt)
    with pytest.raises(SafetyFilterError, match="dt"):
        SafetyFilter(dt)


def test_alpha_dt_of_one_is_the_longest_period_allowed(column) -> None:
    config = SafetyFilterConfig(alpha_manway=2.0, alpha_rim=0.5)
    assert SafetyFilter.from_column(column, 0, 0.5, config).dt == 0.5
    with pytest.raises(SafetyFilterError, match="dt"):
        SafetyFilter.from_column(column, 0, 0.5 + 1e-9, config)
