"""Rectangle geometry: signed distance, its Jacobian, the minimum-area rectangle, the fit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from player.perception import Rectangle, fit_rectangle, minimum_area_rectangle, side_coverage
from player.perception.rectangle_fit import rectangle_jacobian, rectangle_residuals


def boundary(rectangle: Rectangle, n: int, rng, noise: float = 0.0) -> np.ndarray:
    """n points on the rectangle's boundary, uniformly by length, with normal noise [m]."""
    vertices = rectangle.vertices()
    edges = np.roll(vertices, -1, axis=0) - vertices
    lengths = np.linalg.norm(edges, axis=1)
    side = rng.choice(4, n, p=lengths / lengths.sum())
    t = rng.uniform(0, 1, n)
    points = vertices[side] + t[:, None] * edges[side]
    return points + noise * rng.standard_normal((n, 2))


def test_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(0)
    x = np.array([0.1, -0.2, 0.4, 0.7, 0.38])
    points = rng.uniform(-0.7, 0.7, (300, 2))
    step = 1e-7
    numeric = np.stack(
        [
            (rectangle_residuals(x + e, points) - rectangle_residuals(x - e, points)) / (2 * step)
            for e in np.eye(5) * step
        ],
        axis=1,
    )
    np.testing.assert_allclose(rectangle_jacobian(x, points), numeric, atol=1e-6)


def test_signed_distance_of_simple_points() -> None:
    square = Rectangle.canonical(np.zeros(2), 0.0, 2.0, 1.0)
    points = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 0.25], [2.0, 1.5]])
    np.testing.assert_allclose(
        square.signed_distance(points), [-0.5, 1.0, -0.25, math.hypot(1.0, 1.0)]
    )


@pytest.mark.parametrize("yaw", [0.0, 0.3, 1.4, -1.2])
def test_canonical_form_and_vertex_order(yaw: float) -> None:
    rectangle = Rectangle.canonical(np.array([1.0, 2.0]), yaw + math.pi, 0.38, 0.7)
    assert rectangle.length == 0.7 and rectangle.width == 0.38
    assert -0.5 * math.pi < rectangle.yaw <= 0.5 * math.pi
    v = rectangle.vertices()
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert math.isclose(area, 0.7 * 0.38)  # counter-clockwise
    np.testing.assert_allclose(v.mean(axis=0), [1.0, 2.0])


def test_minimum_area_rectangle_of_a_filled_rotated_rectangle() -> None:
    rng = np.random.default_rng(1)
    truth = Rectangle.canonical(np.array([0.3, -0.1]), 0.6, 0.7, 0.38)
    local = rng.uniform(-0.5, 0.5, (4000, 2)) * [truth.length, truth.width]
    points = local @ truth.rotation.T + truth.center
    found = minimum_area_rectangle(points)
    assert found is not None
    np.testing.assert_allclose(found.center, truth.center, atol=5e-3)
    assert abs(found.yaw - truth.yaw) < 1e-2
    assert abs(found.length - truth.length) < 1e-2 and abs(found.width - truth.width) < 1e-2
    assert minimum_area_rectangle(np.zeros((5, 2))) is None


def test_fit_recovers_the_rectangle_from_noisy_edges_with_outliers() -> None:
    rng = np.random.default_rng(2)
    truth = Rectangle.canonical(np.array([0.5, 0.2]), -0.4, 0.6985, 0.381)
    samples = np.vstack([boundary(truth, 1500, rng, noise=0.004), rng.uniform(-0.5, 1.5, (80, 2))])
    start = Rectangle.canonical(truth.center + [0.03, -0.02], truth.yaw + 0.08, 0.6, 0.33)
    fitted, residuals = fit_rectangle(samples, start)
    assert np.abs(fitted.vertices() - truth.vertices()).max() < 4e-3
    assert np.median(np.abs(residuals)) < 0.005


def test_side_coverage_sees_a_half_observed_side() -> None:
    rng = np.random.default_rng(3)
    truth = Rectangle.canonical(np.zeros(2), 0.0, 1.0, 0.5)
    samples = boundary(truth, 4000, rng)
    local = truth.local(samples)
    # Drop the right half of side 0 (the +w side, from vertex 0 at +u to vertex 1 at -u).
    samples = samples[~((local[:, 1] > 0.24) & (local[:, 0] > 0.0))]
    coverage = side_coverage(truth, samples, tolerance=0.01)
    assert abs(coverage[0] - 0.5) <= 1 / 16 + 1e-9
    np.testing.assert_allclose(coverage[1:], 1.0)
