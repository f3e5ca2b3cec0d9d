"""The Kinect-like noise model, on synthetic clean images."""

from __future__ import annotations

import math

import numpy as np
import pytest

from player.backends.depth_noise import MISSING, DepthNoiseConfig, DepthNoiseModel
from player.exceptions import SensorError
from player.perception import CameraIntrinsics

CAMERA = CameraIntrinsics.from_fovy(160, 120, math.radians(65.0))


def flat(depth: float) -> np.ndarray:
    """A wall facing the camera: constant depth [m]."""
    return np.full(CAMERA.shape, depth)


@pytest.mark.parametrize("depth", [1.0, 3.0])
def test_noise_standard_deviation_grows_quadratically(depth: float) -> None:
    config = DepthNoiseConfig()
    noisy = DepthNoiseModel(CAMERA, config, seed=0).apply(flat(depth))
    valid = noisy[noisy != MISSING]
    assert valid.size > 0.95 * noisy.size
    expected = config.sigma_base + config.sigma_quadratic * depth**2
    assert abs(np.std(valid) - expected) < 0.05 * expected
    assert abs(np.mean(valid) - depth) < 4 * expected / math.sqrt(valid.size)


def test_out_of_range_is_missing() -> None:
    model = DepthNoiseModel(CAMERA, seed=0)
    assert np.all(model.apply(flat(0.3)) == MISSING)
    assert np.all(model.apply(flat(6.0)) == MISSING)
    assert np.mean(model.apply(flat(2.0)) == MISSING) < 0.05


def test_dropout_rate() -> None:
    noisy = DepthNoiseModel(CAMERA, DepthNoiseConfig(dropout=0.6), seed=1).apply(flat(2.0))
    rate = np.mean(noisy == MISSING)
    n = noisy.size
    assert abs(rate - 0.6) < 4 * math.sqrt(0.6 * 0.4 / n) + 0.02  # border pixels may add


def test_depth_edges_are_missing() -> None:
    clean = flat(1.0)
    clean[:, 80:] = 2.0
    noisy = DepthNoiseModel(CAMERA, DepthNoiseConfig(edge_width=2), seed=0).apply(clean)
    assert np.all(noisy[:, 78:82] == MISSING)
    assert np.mean(noisy[:, 10:70] == MISSING) < 0.05
    assert np.mean(noisy[:, 90:150] == MISSING) < 0.05


def test_grazing_incidence_is_missing() -> None:
    """A floor seen nearly edge-on: rays more grazing than ``max_incidence`` get nothing."""
    rays = CAMERA.ray_directions()
    # Plane y = 0.5 m below the optical axis (camera looking level): depth z = 0.5 / ray_y.
    with np.errstate(divide="ignore"):
        clean = np.where(rays[..., 1] > 0.0, 0.5 / rays[..., 1], 0.0)
    clean = np.clip(clean, 0.0, 20.0)
    config = DepthNoiseConfig()
    noisy = DepthNoiseModel(CAMERA, config, seed=0).apply(clean)
    incidence = np.arccos(np.abs(rays[..., 1]) / np.linalg.norm(rays, axis=-1))
    in_range = (clean > config.min_depth + 0.1) & (clean < config.max_depth - 0.1)
    steep = in_range & (incidence < config.max_incidence - 0.02)
    grazing = in_range & (incidence > config.max_incidence + 0.02)
    assert grazing.sum() > 100 and steep.sum() > 100
    assert np.all(noisy[grazing] == MISSING)
    assert np.mean(noisy[steep] == MISSING) < 0.1


def test_same_seed_same_image_and_fresh_draws_differ() -> None:
    clean = flat(1.5)
    a = DepthNoiseModel(CAMERA, seed=7)
    b = DepthNoiseModel(CAMERA, seed=7)
    first = a.apply(clean)
    np.testing.assert_array_equal(first, b.apply(clean))
    assert not np.array_equal(first, a.apply(clean))


def test_bad_clean_images_and_configs_raise() -> None:
    model = DepthNoiseModel(CAMERA, seed=0)
    with pytest.raises(SensorError, match="shape"):
        model.apply(np.ones((10, 10)))
    bad = flat(1.0)
    bad[3, 4] = np.nan
    with pytest.raises(SensorError, match="non-finite"):
        model.apply(bad)
    with pytest.raises(ValueError, match="dropout"):
        DepthNoiseConfig(dropout=1.0)
    with pytest.raises(ValueError, match="min_depth"):
        DepthNoiseConfig(min_depth=6.0)
