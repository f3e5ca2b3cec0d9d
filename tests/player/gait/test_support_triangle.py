"""Support triangle: incentre, shrinking, nearest point."""

from __future__ import annotations

import numpy as np
import pytest

from player.gait import SupportTriangle


def _random_triangle(rng: np.random.Generator) -> SupportTriangle:
    while True:
        v = rng.uniform(-0.3, 0.3, (3, 2))
        triangle = SupportTriangle(v)
        if triangle.inradius > 0.02:
            return triangle


def _barycentric_samples(v: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    w = rng.dirichlet(np.ones(3), n)
    return w @ v


def test_incentre_is_equidistant_from_the_sides() -> None:
    rng = np.random.default_rng(12)
    for _ in range(100):
        triangle = _random_triangle(rng)
        np.testing.assert_allclose(
            triangle.signed_distances(triangle.incentre), triangle.inradius, rtol=1e-10
        )


def test_shrunk_triangle_keeps_the_margin() -> None:
    rng = np.random.default_rng(13)
    for _ in range(100):
        triangle = _random_triangle(rng)
        margin = rng.uniform(0.0, triangle.inradius)
        core = triangle.shrunk(margin)
        for p in _barycentric_samples(core.vertices_in_world, rng, 50):
            assert triangle.stability_margin(p) >= margin - 1e-12
        for vertex in core.vertices_in_world:  # tight: the core's vertices touch the margin
            assert triangle.stability_margin(vertex) == pytest.approx(margin, abs=1e-12)
        assert triangle.shrunk(triangle.inradius * 1.001) is None


def test_nearest_point_is_in_the_triangle_and_nearest() -> None:
    rng = np.random.default_rng(14)
    for _ in range(100):
        triangle = _random_triangle(rng)
        samples = _barycentric_samples(triangle.vertices_in_world, rng, 4000)
        for p in rng.uniform(-0.5, 0.5, (5, 2)):
            q = triangle.nearest_point(p)
            assert triangle.stability_margin(q) >= -1e-12
            brute = np.min(np.linalg.norm(samples - p, axis=1))
            assert np.linalg.norm(q - p) <= brute + 1e-12
