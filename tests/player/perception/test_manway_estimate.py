"""``ManwayEstimate.from_vertices`` conventions and the plausibility check."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from models.column import Manway
from player.perception import ManwayEstimate, check_plausibility

MANWAY = Manway(center_in_tray=(0.254, 0.05), yaw=1.3)
HEIGHT = 1.1176  # [m]


def corners(manway: Manway = MANWAY, shift: int = 0) -> np.ndarray:
    xy = np.roll(manway.vertices_in_tray(), shift, axis=0)
    return np.column_stack([xy, np.full(4, HEIGHT)])


def estimate(vertices: np.ndarray, residual: float = 0.001) -> ManwayEstimate:
    return ManwayEstimate.from_vertices(
        vertices,
        MANWAY.center_in_tray,
        n_samples=1,
        residual=residual,
        spread=0.0,
        timestamp=0.0,
        confidence=1.0,
    )


@pytest.mark.parametrize("shift", [0, 1, 2, 3])
def test_any_cyclic_order_gives_the_canonical_estimate(shift: int) -> None:
    result = estimate(corners(shift=shift))
    assert math.isclose(result.length, MANWAY.length) and math.isclose(result.width, MANWAY.width)
    assert math.isclose(result.yaw, MANWAY.yaw)  # 1.3 rad is already canonical
    np.testing.assert_allclose(result.vertices_in_world, corners(), atol=1e-12)
    np.testing.assert_allclose(result.center_in_world, [*MANWAY.center_in_tray, HEIGHT])
    np.testing.assert_allclose(result.tray_center_in_world, [0.0, 0.0, HEIGHT], atol=1e-12)


def test_yaw_beyond_a_quarter_turn_is_wrapped_by_pi() -> None:
    turned = dataclasses.replace(MANWAY, yaw=2.5)
    result = estimate(corners(turned))
    assert math.isclose(result.yaw, 2.5 - math.pi)
    # Same corner set, re-ordered by two.
    np.testing.assert_allclose(
        result.vertices_in_world, np.roll(corners(turned), 2, axis=0), atol=1e-12
    )


def test_plausibility_accepts_the_truth_and_names_each_failure() -> None:
    radius = 0.889
    assert check_plausibility(estimate(corners()), MANWAY, radius) is None
    longer = dataclasses.replace(MANWAY, length=MANWAY.length + 0.05)
    assert "long side" in check_plausibility(estimate(corners(longer)), MANWAY, radius)
    narrower = dataclasses.replace(MANWAY, width=MANWAY.width - 0.05)
    assert "short side" in check_plausibility(estimate(corners(narrower)), MANWAY, radius)
    assert "RMS" in check_plausibility(estimate(corners(), residual=0.05), MANWAY, radius)
    tilted = corners()
    tilted[:2, 2] += 0.2
    assert "tilted" in check_plausibility(estimate(tilted), MANWAY, radius)
    assert "off the plate" in check_plausibility(estimate(corners()), MANWAY, 0.5)
