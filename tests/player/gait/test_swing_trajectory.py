"""Swing cubics: boundary conditions, apex, and derivatives against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from player.gait import GaitError, SwingTrajectory


def _random_swing(rng: np.random.Generator) -> SwingTrajectory:
    start = rng.uniform(-1, 1, 3)
    target = start + rng.uniform(-0.15, 0.15, 3) * [1, 1, 0.2]
    return SwingTrajectory(start, target, rng.uniform(0.2, 0.8), rng.uniform(0.0, 0.1))


def test_boundary_conditions_and_apex() -> None:
    rng = np.random.default_rng(10)
    for _ in range(50):
        swing = _random_swing(rng)
        T = swing.duration
        p, v, _ = swing.sample(0.0)
        np.testing.assert_allclose(p, swing.start_in_world, atol=1e-15)
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        p, v, _ = swing.sample(T)
        np.testing.assert_allclose(p, swing.target_in_world, atol=1e-15)
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        p, v, _ = swing.sample(T / 2)
        apex = max(swing.start_in_world[2], swing.target_in_world[2]) + swing.apex_height
        assert p[2] == pytest.approx(apex) and v[2] == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(
            p[:2], 0.5 * (swing.start_in_world[:2] + swing.target_in_world[:2]), atol=1e-12
        )
        heights = [swing.sample(t)[0][2] for t in np.linspace(0, T, 101)]
        assert max(heights) == pytest.approx(apex)
        assert min(heights) >= min(swing.start_in_world[2], swing.target_in_world[2]) - 1e-12
        # before and after the swing, the foot rests at its ends
        np.testing.assert_allclose(swing.sample(-1.0)[0], swing.start_in_world)
        p, v, a = swing.sample(T + 1.0)
        np.testing.assert_allclose(p, swing.target_in_world)
        assert not v.any() and not a.any()


def test_velocity_and_acceleration_are_derivatives() -> None:
    rng = np.random.default_rng(11)
    step = 1e-6
    for _ in range(30):
        swing = _random_swing(rng)
        T = swing.duration
        for t in rng.uniform(0.01 * T, 0.99 * T, 20):
            if abs(t - T / 2) < 1e-3 * T:
                continue  # acceleration jumps at the apex
            p_plus = swing.sample(t + step)[0].copy()
            v_plus = swing.sample(t + step)[1].copy()
            p_minus = swing.sample(t - step)[0].copy()
            v_minus = swing.sample(t - step)[1].copy()
            _, v, a = swing.sample(t)
            np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * step), atol=1e-7)
            np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * step), atol=1e-5)


def test_sample_reuses_its_buffers() -> None:
    swing = SwingTrajectory(np.zeros(3), np.array([0.1, 0.0, 0.0]), 0.4, 0.05)
    first = swing.sample(0.1)
    second = swing.sample(0.2)
    assert all(a is b for a, b in zip(first, second, strict=True))


@pytest.mark.parametrize("duration, apex", [(0.0, 0.05), (0.4, -0.01), (float("nan"), 0.05)])
def test_bad_parameters_are_rejected(duration: float, apex: float) -> None:
    with pytest.raises(GaitError):
        SwingTrajectory(np.zeros(3), np.ones(3), duration, apex)
