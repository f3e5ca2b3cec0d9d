"""The support polygon (monotone-chain hull) and a point's signed distance to it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from player.verification.support_polygon import convex_hull, signed_distances, support_margin

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # [m] counter-clockwise


def _area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_the_hull_of_a_square_with_inner_edge_and_duplicate_points_is_its_corners():
    points = np.vstack([SQUARE[::-1], [[0.5, 0.5], [0.5, 0.0], [1.0, 0.3], [0.0, 0.0]]])
    hull = convex_hull(points)
    assert len(hull) == 4 and _area(hull) == pytest.approx(1.0)  # counter-clockwise
    assert {tuple(v) for v in hull} == {tuple(v) for v in SQUARE}


def test_the_hull_matches_qhull_on_random_points_and_ignores_z():
    rng = np.random.default_rng(7)
    for _ in range(20):
        points = rng.normal(size=(int(rng.integers(3, 12)), 3))
        hull = convex_hull(points)
        reference = points[ConvexHull(points[:, :2]).vertices, :2]
        assert {tuple(v) for v in hull} == {tuple(v) for v in reference}
        assert _area(hull) > 0.0


@pytest.mark.parametrize(
    "points",
    [
        np.empty((0, 3)),
        np.array([[0.3, 0.2, 0.0]]),
        np.array([[0.0, 0.0], [1.0, 1.0]]),
        np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]]),  # collinear
        np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]),  # one point thrice
    ],
)
def test_fewer_than_three_non_collinear_points_support_nothing(points):
    assert len(convex_hull(points)) < 3
    assert support_margin(np.array([0.5, 0.5, 0.3]), points) == -math.inf


@pytest.mark.parametrize(
    ("point", "distance"),
    [
        ((0.5, 0.5), 0.5),  # centre
        ((0.2, 0.6), 0.2),  # nearest the left edge
        ((0.99, 0.5), 0.01),
        ((1.0, 0.5), 0.0),  # on an edge
        ((0.0, 0.0), 0.0),  # at a corner
        ((1.5, 0.5), -0.5),  # beside an edge
        ((-0.3, -0.4), -0.5),  # beyond a corner: the distance to the corner, not to a line
        ((2.0, 2.0), -math.sqrt(2.0)),
    ],
)
def test_signed_distance_to_the_square_is_positive_inside_and_negative_outside(point, distance):
    for polygon in (SQUARE, SQUARE[::-1]):  # either orientation
        assert signed_distances(np.array([point]), polygon)[0] == pytest.approx(distance)
    assert support_margin(np.array([*point, 0.4]), SQUARE) == pytest.approx(distance)


def test_signed_distances_are_per_point_and_match_a_brute_force_distance():
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 2.0, size=(200, 2))
    got = signed_distances(points, SQUARE)
    # The boundary sampled finely: |d| is the distance to it, the sign says inside.
    s = np.linspace(0.0, 1.0, 2001)
    boundary = np.vstack(
        [np.c_[s, 0 * s], np.c_[1 + 0 * s, s], np.c_[s, 1 + 0 * s], np.c_[0 * s, s]]
    )
    nearest = np.linalg.norm(points[:, None] - boundary[None], axis=2).min(axis=1)
    inside = np.all((points > 0.0) & (points < 1.0), axis=1)
    np.testing.assert_allclose(got, np.where(inside, nearest, -nearest), atol=1e-3)


def test_a_degenerate_polygon_gives_minus_infinity_to_every_point():
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert np.all(signed_distances(np.zeros((3, 2)), line) == -math.inf)
    assert np.all(signed_distances(np.zeros((2, 2)), SQUARE[:2]) == -math.inf)


def test_the_support_margin_of_a_triangle_of_three_feet():
    feet = np.array([[0.2, 0.13, 0.0], [-0.2, 0.13, 0.0], [-0.2, -0.13, 0.0]])  # [m]
    # The CoM on the hypotenuse from (0.2, 0.13) to (-0.2, -0.13): no margin.
    assert support_margin(np.zeros(3), feet) == pytest.approx(0.0, abs=1e-12)
    hypotenuse = np.array([0.4, 0.26]) / np.hypot(0.4, 0.26)
    inward = np.array([-hypotenuse[1], hypotenuse[0]])
    assert support_margin(np.r_[0.03 * inward, 0.3], feet) == pytest.approx(0.03)
    assert support_margin(np.r_[-0.03 * inward, 0.3], feet) == pytest.approx(-0.03)
