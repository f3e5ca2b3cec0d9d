"""The closed-form planar QP against cvxpy and against LP feasibility."""

from __future__ import annotations

import numpy as np
import pytest

from player.safety import solve_planar_cbf_qp
from tests.player.safety.reference_qp import hierarchical_qp, jointly_feasible


def _random_problem(rng: np.random.Generator):
    lo = -rng.uniform(0.0, 0.3, 2)
    hi = rng.uniform(0.0, 0.3, 2)
    k = rng.uniform(-0.6, 0.6, 2)
    G = rng.normal(size=(2, 2)) * rng.uniform(0.1, 3.0)
    if rng.random() < 0.1:
        G[1] = -G[0] * rng.uniform(0.5, 2.0)  # opposed half-planes
    if rng.random() < 0.1:
        G[1] = G[0] * rng.uniform(0.5, 2.0)  # parallel half-planes
    if rng.random() < 0.1:
        G[rng.integers(2), rng.integers(2)] = 0.0  # axis-aligned
    b = rng.uniform(-0.3, 0.3, 2)
    use = rng.random(2) < 0.85
    return k, G, b, lo, hi, use


def _solve(k, G, b, lo, hi, use):
    return solve_planar_cbf_qp(
        k[0], k[1], G[0, 0], G[0, 1], b[0], bool(use[0]), G[1, 0], G[1, 1], b[1], bool(use[1]),
        lo[0], hi[0], lo[1], hi[1],
    )  # fmt: skip


def test_feasible_problems_are_solved_without_relaxation_and_satisfy_everything() -> None:
    rng = np.random.default_rng(3)
    n_feasible = 0
    for _ in range(2000):
        k, G, b, lo, hi, use = _random_problem(rng)
        x, y, relaxed_1, relaxed_2, _, _ = _solve(k, G, b, lo, hi, use)
        nu = np.array([x, y])
        assert np.all(nu >= lo - 1e-12) and np.all(nu <= hi + 1e-12)
        if jointly_feasible(G[use], b[use], lo, hi):
            n_feasible += 1
            assert not relaxed_1 and not relaxed_2
            assert np.all(G[use] @ nu >= b[use] - 1e-9)
    assert n_feasible > 700  # the sample exercises the feasible case


def test_matches_the_cvxpy_solution() -> None:
    """1e-6 against a plain QP when feasible; 1e-5 against the (degenerate, interior-point)
    hierarchy of cvxpy solves when relaxed, where the relaxed set can be a sliver."""
    rng = np.random.default_rng(4)
    n_relaxed = 0
    for _ in range(250):
        k, G, b, lo, hi, use = _random_problem(rng)
        x, y, relaxed_1, relaxed_2, active_1, active_2 = _solve(k, G, b, lo, hi, use)
        relaxed = relaxed_1 or relaxed_2
        n_relaxed += relaxed
        reference = hierarchical_qp(k, G[use], b[use], lo, hi)
        np.testing.assert_allclose([x, y], reference, atol=1e-5 if relaxed else 1e-6)
        for active, row, offset, on in zip((active_1, active_2), G, b, use, strict=True):
            if relaxed:
                continue  # binding on the lowered offset, checked in the next test
            slack = row @ [x, y] - offset
            if not on or slack > 1e-7:
                assert not active
            if active:
                assert abs(slack) < 1e-7
    assert n_relaxed > 10  # the sample exercises the relaxation


def test_inside_the_safe_set_the_fast_path_matches_the_cvxpy_solution() -> None:
    """b <= 0 (inside the safe set): the one-binding-line shortcut gives the optimum."""
    rng = np.random.default_rng(6)
    n_binding = 0
    for _ in range(300):
        k, G, b, lo, hi, use = _random_problem(rng)
        b = -np.abs(b)
        x, y, relaxed_1, relaxed_2, active_1, active_2 = _solve(k, G, b, lo, hi, use)
        assert not relaxed_1 and not relaxed_2
        n_binding += active_1 != active_2
        np.testing.assert_allclose([x, y], hierarchical_qp(k, G[use], b[use], lo, hi), atol=1e-6)
    assert n_binding > 50  # the sample exercises one binding half-plane


def test_relaxation_reaches_the_least_violation_of_the_higher_priority_row() -> None:
    rng = np.random.default_rng(5)
    for _ in range(2000):
        k, G, b, lo, hi, use = _random_problem(rng)
        use[0] = True
        x, y, relaxed_1, *_ = _solve(k, G, b, lo, hi, use)
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        best = max(corners @ G[0])  # an LP over a box peaks at a corner
        assert relaxed_1 == (best < b[0] - 1e-10)
        assert G[0] @ [x, y] >= min(b[0], best) - 1e-9


def test_higher_priority_wins_when_the_two_conflict() -> None:
    # h1 asks nu_x >= 0.05, h2 asks nu_x <= -0.05: only h1 is kept, h2 minimally violated
    x, y, relaxed_1, relaxed_2, active_1, _ = solve_planar_cbf_qp(
        -0.2, 0.03, 1.0, 0.0, 0.05, True, -1.0, 0.0, 0.05, True, -0.1, 0.1, -0.1, 0.1
    )
    assert (relaxed_1, relaxed_2) == (False, True)
    assert x == pytest.approx(0.05) and y == pytest.approx(0.03) and active_1


def test_a_vanishing_gradient_with_a_positive_offset_is_relaxed() -> None:
    x, y, relaxed_1, relaxed_2, *_ = solve_planar_cbf_qp(
        0.05, -0.02, 0.0, 0.0, 1.0, True, 0.0, 0.0, -1.0, True, -0.1, 0.1, -0.1, 0.1
    )
    assert relaxed_1 and not relaxed_2
    assert (x, y) == pytest.approx((0.05, -0.02))
