"""RANSAC plane fit on synthetic clouds."""

from __future__ import annotations

import numpy as np

from player.perception import fit_plane_ransac


def plane_points(rng, normal, offset, n, noise=0.002, extent=1.0):
    """n points near the plane normal . p + offset = 0."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    basis = np.linalg.svd(normal[None, :])[2][1:]
    uv = rng.uniform(-extent, extent, (n, 2))
    return uv @ basis - offset * normal + noise * rng.standard_normal((n, 1)) * normal


def test_recovers_a_plane_among_outliers() -> None:
    rng = np.random.default_rng(0)
    normal = np.array([0.1, -0.9, 0.4])
    normal /= np.linalg.norm(normal)
    points = np.vstack([plane_points(rng, normal, 0.7, 3000), rng.uniform(-2, 2, (2000, 3))])
    plane = fit_plane_ransac(points, np.random.default_rng(1), normal_prior=normal)
    assert plane is not None
    np.testing.assert_allclose(plane.normal, normal, atol=2e-3)
    assert abs(plane.offset - 0.7) < 2e-3
    assert 3000 <= plane.n_inliers < 3200
    assert plane.rms < 0.003


def test_prior_rejects_a_bigger_plane_of_the_wrong_orientation() -> None:
    rng = np.random.default_rng(2)
    up = np.array([0.0, 0.0, 1.0])
    wall = plane_points(rng, [1.0, 0.0, 0.0], -1.0, 4000)
    floor = plane_points(rng, up, 0.5, 1500)
    points = np.vstack([wall, floor])
    free = fit_plane_ransac(points, np.random.default_rng(3))
    assert free is not None and abs(abs(free.normal[0]) - 1.0) < 1e-2  # the wall wins
    level = fit_plane_ransac(points, np.random.default_rng(3), normal_prior=up)
    assert level is not None and level.normal @ up > 0.999 and abs(level.offset - 0.5) < 3e-3


def test_offset_range_selects_the_upper_of_two_level_planes() -> None:
    rng = np.random.default_rng(4)
    up = np.array([0.0, 0.0, 1.0])
    upper = plane_points(rng, up, 0.35, 1000)  # 0.35 m below the camera
    lower = plane_points(rng, up, 0.91, 3000)  # the tray below, seen through a hole
    points = np.vstack([upper, lower])
    assert (
        abs(fit_plane_ransac(points, np.random.default_rng(5), normal_prior=up).offset - 0.91)
        < 3e-3
    )
    chosen = fit_plane_ransac(
        points, np.random.default_rng(5), normal_prior=up, offset_range=(0.25, 0.45)
    )
    assert chosen is not None and abs(chosen.offset - 0.35) < 3e-3


def test_degenerate_inputs_give_none() -> None:
    rng = np.random.default_rng(6)
    assert fit_plane_ransac(np.zeros((2, 3)), rng) is None
    wall = plane_points(rng, [1.0, 0.0, 0.0], -1.0, 500)
    assert fit_plane_ransac(wall, rng, normal_prior=np.array([0.0, 0.0, 1.0])) is None
