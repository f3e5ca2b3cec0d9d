"""The N-sample average: alignment, outlier rejection, giving up, plausibility."""

from __future__ import annotations

import numpy as np

from models.column import Manway
from player.perception import (
    ManwayAccumulator,
    ManwayAccumulatorConfig,
    ManwayEstimate,
    ManwayNotFound,
)

MANWAY = Manway(center_in_tray=(0.254, 0.0), yaw=np.pi / 2)
RADIUS = 0.889  # [m]
TRUTH = np.column_stack([MANWAY.vertices_in_tray(), np.full(4, 1.1176)])


def detection(vertices: np.ndarray, t: float, confidence: float = 0.9) -> ManwayEstimate:
    return ManwayEstimate.from_vertices(
        vertices,
        MANWAY.center_in_tray,
        n_samples=1,
        residual=0.002,
        spread=0.0,
        timestamp=t,
        confidence=confidence,
    )


def test_average_of_noisy_detections_in_any_order_converges() -> None:
    rng = np.random.default_rng(0)
    accumulator = ManwayAccumulator(MANWAY, RADIUS)
    result = None
    for k in range(100):
        noisy = TRUTH + 0.005 * rng.standard_normal((4, 3))
        # Half of them come with the long side pointing the other way.
        result = accumulator.add(detection(np.roll(noisy, 2 * (k % 2), axis=0), 0.01 * k))
        assert (result is None) == (k < 99)
    assert isinstance(result, ManwayEstimate)
    assert result.n_samples == 100 and result.timestamp == 0.99
    assert np.abs(result.vertices_in_world - TRUTH).max() < 4 * 0.005 / np.sqrt(100) + 1e-3
    assert 0.005 < result.spread < 0.012  # sqrt(3) * 0.005 m expected
    assert abs(result.confidence - 0.9) < 1e-9


def test_outliers_are_dropped_and_lower_the_confidence() -> None:
    config = ManwayAccumulatorConfig(n_samples=20)
    accumulator = ManwayAccumulator(MANWAY, RADIUS, config)
    result = None
    for k in range(20):
        vertices = TRUTH + ([0.3, 0.0, 0.0] if k % 5 == 0 else 0.0)
        result = accumulator.add(detection(vertices, k))
    assert isinstance(result, ManwayEstimate)
    np.testing.assert_allclose(result.vertices_in_world, TRUTH, atol=1e-12)
    assert result.n_samples == 16 and abs(result.confidence - 0.9 * 16 / 20) < 1e-9


def test_gives_up_after_max_attempts_and_reports_why() -> None:
    config = ManwayAccumulatorConfig(n_samples=10, max_attempts=30)
    accumulator = ManwayAccumulator(MANWAY, RADIUS, config)
    results = [accumulator.add(ManwayNotFound("no hole in view: 12 pixels", k)) for k in range(29)]
    assert all(r is None for r in results)
    accumulator.add(detection(TRUTH, 29.0))
    assert accumulator.n_attempts == 30
    final = accumulator.estimate()
    assert final.found  # one good sample so far, if the caller asks
    accumulator.reset()
    for k in range(29):
        accumulator.add(ManwayNotFound("no hole in view: 3 pixels", k))
    final = accumulator.add(ManwayNotFound("no plate in view: 0 points", 29))
    assert isinstance(final, ManwayNotFound)
    assert "no hole in view (29)" in final.reason and "0 of 10 in 30 images" in final.reason


def test_disagreeing_detections_are_not_averaged() -> None:
    accumulator = ManwayAccumulator(MANWAY, RADIUS, ManwayAccumulatorConfig(n_samples=4))
    result = None
    for k, dx in enumerate([0.0, 0.0, 0.2, 0.2]):
        result = accumulator.add(detection(TRUTH + [dx, 0.0, 0.0], k))
    assert isinstance(result, ManwayNotFound) and "disagree" in result.reason


def test_implausible_average_is_rejected() -> None:
    wrong = Manway(center_in_tray=(0.254, 0.0), yaw=np.pi / 2, length=0.6)
    accumulator = ManwayAccumulator(wrong, RADIUS, ManwayAccumulatorConfig(n_samples=3))
    result = None
    for k in range(3):
        result = accumulator.add(detection(TRUTH, k))
    assert isinstance(result, ManwayNotFound) and "implausible size" in result.reason
