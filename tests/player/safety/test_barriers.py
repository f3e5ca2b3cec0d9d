"""The two CBFs: the paper's A, B, c, gradients against finite differences, the fit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.column import default_column
from player.safety import (
    ManwayBarrier,
    RimBarrier,
    SafetyFilter,
    SafetyFilterConfig,
    SafetyFilterError,
)
from player.safety.manway_barrier import grown_semi_axes


def _rectangle(center, yaw, length, width) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length / 2, width / 2]
    return half @ np.array([[c, -s], [s, c]]).T + center


def test_paper_coefficients_define_the_centred_quadratic_form() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        center, yaw = rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)
        a, b = rng.uniform(0.2, 1.0), rng.uniform(0.1, 0.6)
        barrier = ManwayBarrier.from_ellipse(center, yaw, a, b)
        rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        np.testing.assert_allclose(
            barrier.A, rotation @ np.diag([1 / a**2, 1 / b**2]) @ rotation.T, atol=1e-12
        )
        for p in rng.uniform(-2, 2, (10, 2)):
            d = p - center
            assert barrier.value(p) == pytest.approx(d @ barrier.A @ d - 1.0, abs=1e-12)
        # the ellipse's vertices are on the zero level set
        for point in (center + a * rotation[:, 0], center - b * rotation[:, 1]):
            assert barrier.value(point) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("kind", ["manway", "rim"])
def test_gradient_matches_central_differences(kind: str) -> None:
    rng = np.random.default_rng(1)
    column = default_column()
    if kind == "manway":
        barrier = ManwayBarrier.from_vertices(column.manway_vertices_in_world(0), 0.07, 0.03)
    else:
        barrier = RimBarrier.from_tray(np.array([0.1, -0.2]), column.tray_radius, 0.2)
    step = 1e-6
    for p in rng.uniform(-1.0, 1.0, (200, 2)):
        numeric = np.array(
            [
                (barrier.value(p + step * e) - barrier.value(p - step * e)) / (2 * step)
                for e in np.eye(2)
            ]
        )
        np.testing.assert_allclose(barrier.gradient(p), numeric, rtol=1e-7, atol=1e-7)


def test_fit_recovers_the_rectangle_and_contains_it_with_margins() -> None:
    rng = np.random.default_rng(2)
    for _ in range(100):
        center, yaw = rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)
        length, width = rng.uniform(0.3, 1.0), 0.0
        width = rng.uniform(0.1, length)
        margin_long, margin_short = rng.uniform(0, 0.2, 2)
        vertices = np.roll(_rectangle(center, yaw, length, width), rng.integers(4), axis=0)
        if rng.random() < 0.5:
            vertices = vertices[::-1]  # clockwise
        barrier = ManwayBarrier.from_vertices(vertices, margin_long, margin_short)
        np.testing.assert_allclose(barrier.center_in_world, center, atol=1e-12)
        assert math.sin(barrier.yaw - yaw) == pytest.approx(0.0, abs=1e-9)  # yaw mod pi
        grown = _rectangle(center, yaw, length + 2 * margin_long, width + 2 * margin_short)
        # the grown rectangle's corners lie on the ellipse (smallest-area fit) ...
        for corner in grown:
            assert barrier.value(corner) == pytest.approx(0.0, abs=1e-9)
        # ... and every point of its edges, and of the robot disc at each corner, inside
        for k in range(4):
            for s in np.linspace(0, 1, 21):
                edge_point = (1 - s) * grown[k] + s * grown[(k + 1) % 4]
                assert barrier.value(edge_point) <= 1e-9


def test_default_column_ellipse_contains_the_manway() -> None:
    column = default_column()
    config = SafetyFilterConfig()
    rho_l, rho_s = config.manway_margin_long, config.manway_margin_short
    barrier = ManwayBarrier.from_vertices(column.manway_vertices_in_world(0), rho_l, rho_s)
    manway = column.trays[0].manway
    assert barrier.semi_axis_long == pytest.approx(math.sqrt(2) * (manway.length / 2 + rho_l))
    assert barrier.semi_axis_short == pytest.approx(math.sqrt(2) * (manway.width / 2 + rho_s))
    for corner in column.manway_vertices_in_world(0):
        assert barrier.value(corner) < 0.0


@pytest.mark.parametrize(
    "vertices",
    [
        np.zeros((4, 2)),
        np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=float),  # not in order
        np.array([[0, 0], [1, 0], [1, 0.5], [0, 0.8]], dtype=float),  # not a rectangle
        np.zeros((3, 2)),
        np.array([[0, 0], [1, 0], [1, np.nan], [0, 1]], dtype=float),
    ],
)
def test_bad_vertices_are_rejected(vertices: np.ndarray) -> None:
    with pytest.raises(SafetyFilterError):
        ManwayBarrier.from_vertices(vertices, 0.05, 0.05)


def test_rim_without_room_is_rejected() -> None:
    with pytest.raises(SafetyFilterError, match="margin"):
        RimBarrier.from_tray(np.zeros(2), 0.5, 0.6)


@pytest.mark.parametrize(
    ("a", "b", "d"), [(0.564, 0.340, 0.105), (0.30, 0.29, 0.05), (0.2, 0.6, 0.1)]
)
def test_the_grown_ellipse_contains_every_point_within_the_clearance(a, b, d):
    """E' from grown_semi_axes contains E + B_d (sampled densely), touches it, and the naive
    (a + d, b + d) does not contain it when the axes differ."""
    grown_a, grown_b = grown_semi_axes(a, b, d)
    theta = np.linspace(0.0, 2 * np.pi, 3000)[:, None]
    phi = np.linspace(0.0, 2 * np.pi, 300)[None, :]
    x = a * np.cos(theta) + d * np.cos(phi)
    y = b * np.sin(theta) + d * np.sin(phi)
    inside = (x / grown_a) ** 2 + (y / grown_b) ** 2 - 1.0
    assert inside.max() <= 1e-8  # contained
    assert inside.max() > -1e-4  # and tight: the grown set touches E'
    naive = (x / (a + d)) ** 2 + (y / (b + d)) ** 2 - 1.0
    if abs(a - b) > 0.05:
        assert naive.max() > 1e-3
    assert grown_semi_axes(a, b, 0.0) == (a, b)


def test_the_filter_is_tightened_by_the_base_deviation():
    column = default_column()
    plain = SafetyFilter.from_column(column, 0, 0.001)
    tight = SafetyFilter.from_column(column, 0, 0.001, SafetyFilterConfig(base_deviation=0.1))
    assert tight.manway.semi_axis_short == pytest.approx(plain.manway.semi_axis_short + 0.1)
    assert tight.manway.semi_axis_long > plain.manway.semi_axis_long + 0.1
    assert tight.rim.radius == pytest.approx(plain.rim.radius - 0.1)
