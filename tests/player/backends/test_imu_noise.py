"""The IMU error model: truth through the noiseless model, statistics of each error term."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from models.rotations import rotation_from_xyzw, yaw_from_xyzw
from player.backends.imu_noise import ImuNoiseConfig, ImuNoiseModel
from player.exceptions import SensorError

DT = 1e-3  # [s]
QUATERNION = np.array([0.1, -0.2, 0.3, 0.9]) / np.linalg.norm([0.1, -0.2, 0.3, 0.9])
GYRO = np.array([0.3, -0.1, 0.5])  # [rad/s]
ACCEL = np.array([0.4, -0.2, 9.7])  # [m/s^2]
NOISELESS = ImuNoiseConfig.noiseless()


def readings(model: ImuNoiseModel, n: int, dt: float = DT) -> tuple[np.ndarray, ...]:
    """``n`` calls' quaternions (n, 4), rates (n, 3), forces (n, 3) for the fixed truth."""
    out = [model.apply(QUATERNION, GYRO, ACCEL, dt) for _ in range(n)]
    return tuple(np.array(series) for series in zip(*out, strict=True))


def test_noiseless_model_returns_the_truth() -> None:
    quaternions, gyros, accels = readings(ImuNoiseModel(NOISELESS, seed=3), 100)
    assert np.array_equal(quaternions, np.tile(QUATERNION, (100, 1)))
    assert np.array_equal(gyros, np.tile(GYRO, (100, 1)))
    assert np.array_equal(accels, np.tile(ACCEL, (100, 1)))


@pytest.mark.parametrize("dt", [1e-3, 5e-3])
def test_white_noise_std_is_density_over_root_dt(dt: float) -> None:
    config = replace(NOISELESS, gyro_noise_density=2.4e-4, accel_noise_density=1.7e-3)
    _, gyros, accels = readings(ImuNoiseModel(config, seed=1), 20000, dt)
    for series, density, truth in ((gyros, 2.4e-4, GYRO), (accels, 1.7e-3, ACCEL)):
        expected = density / math.sqrt(dt)
        std = series.std(axis=0)
        assert np.all(np.abs(std - expected) < 0.1 * expected)
        assert np.all(np.abs(series.mean(axis=0) - truth) < 4 * expected / math.sqrt(20000))


def test_bias_random_walk_increments() -> None:
    """Each call moves the bias by N(0, sigma^2 dt); the readings carry the bias."""
    config = replace(NOISELESS, gyro_bias_random_walk=2e-4, accel_bias_random_walk=4e-4)
    model = ImuNoiseModel(config, seed=2)
    gyro_bias, accel_bias = [], []
    for _ in range(20000):
        _, gyro, accel = model.apply(QUATERNION, GYRO, ACCEL, DT)
        assert np.allclose(gyro - GYRO, model.gyro_bias, rtol=0.0, atol=1e-15)
        assert np.allclose(accel - ACCEL, model.accel_bias, rtol=0.0, atol=1e-14)
        gyro_bias.append(model.gyro_bias.copy())
        accel_bias.append(model.accel_bias.copy())
    for series, walk in ((gyro_bias, 2e-4), (accel_bias, 4e-4)):
        steps = np.diff(np.array(series), axis=0).std(axis=0)
        expected = walk * math.sqrt(DT)
        assert np.all(np.abs(steps - expected) < 0.1 * expected)


def test_initial_biases_and_tilt_follow_their_std() -> None:
    config = ImuNoiseConfig()
    models = [ImuNoiseModel(config, seed=seed) for seed in range(2000)]
    for values, std in (
        (np.array([m.gyro_bias for m in models]), config.gyro_initial_bias_std),
        (np.array([m.accel_bias for m in models]), config.accel_initial_bias_std),
        (np.array([m.tilt_error for m in models]), config.tilt_error_std),
        (np.array([m.yaw_drift_rate for m in models]), config.yaw_drift_rate_std),
    ):
        assert np.all(np.abs(values.std(axis=0) - std) < 0.1 * std)


def test_tilt_error_is_stationary_and_correlated() -> None:
    """Gauss-Markov: the std stays at sigma_t whatever dt; after tau the correlation is 1/e."""
    config = replace(NOISELESS, tilt_error_std=0.02, tilt_error_time_constant=0.5)
    models = [ImuNoiseModel(config, seed=seed) for seed in range(1000)]
    start = np.array([m.tilt_error.copy() for m in models])
    for model in models:
        for _ in range(50):
            model.apply(QUATERNION, GYRO, ACCEL, 0.01)  # 0.5 s = tau
    end = np.array([m.tilt_error for m in models])
    assert np.all(np.abs(end.std(axis=0) - 0.02) < 0.1 * 0.02)
    correlation = np.mean(start * end, axis=0) / (start.std(axis=0) * end.std(axis=0))
    assert np.all(np.abs(correlation - math.exp(-1.0)) < 0.1)


def test_orientation_error_is_applied_in_the_world_frame() -> None:
    config = replace(NOISELESS, tilt_error_std=0.02, yaw_drift_rate_std=1e-3)
    model = ImuNoiseModel(config, seed=5)
    quaternion, _, _ = model.apply(QUATERNION, GYRO, ACCEL, DT)
    assert math.isclose(np.linalg.norm(quaternion), 1.0, rel_tol=1e-12)
    ex, ey = model.tilt_error
    angle = math.sqrt(ex * ex + ey * ey + model.yaw_error**2)
    axis = np.array([ex, ey, model.yaw_error]) / angle
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    error = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K  # Rodrigues
    expected = error @ rotation_from_xyzw(QUATERNION)
    assert np.allclose(rotation_from_xyzw(quaternion), expected, atol=1e-12)


def test_heading_drifts_at_the_drawn_rate() -> None:
    config = replace(NOISELESS, yaw_drift_rate_std=ImuNoiseConfig().yaw_drift_rate_std)
    model = ImuNoiseModel(config, seed=11)
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    for _ in range(6000):  # 60 s
        quaternion, _, _ = model.apply(upright, GYRO, ACCEL, 0.01)
    assert math.isclose(yaw_from_xyzw(quaternion), model.yaw_drift_rate * 60.0, rel_tol=1e-9)
    assert abs(model.yaw_drift_rate) < 5 * config.yaw_drift_rate_std


def test_same_seed_same_readings() -> None:
    first = readings(ImuNoiseModel(ImuNoiseConfig(), seed=42), 50)
    second = readings(ImuNoiseModel(ImuNoiseConfig(), seed=42), 50)
    other = readings(ImuNoiseModel(ImuNoiseConfig(), seed=43), 50)
    for a, b, c in zip(first, second, other, strict=True):
        assert np.array_equal(a, b)
        assert not np.array_equal(a, c)


def test_bad_inputs_raise() -> None:
    model = ImuNoiseModel()
    with pytest.raises(SensorError, match="true_gyro_in_base"):
        model.apply(QUATERNION, np.array([0.0, math.nan, 0.0]), ACCEL, DT)
    with pytest.raises(SensorError, match="true_quaternion_xyzw"):
        model.apply(QUATERNION[:3], GYRO, ACCEL, DT)
    with pytest.raises(SensorError, match="dt"):
        model.apply(QUATERNION, GYRO, ACCEL, 0.0)
    with pytest.raises(ValueError, match="tilt_error_time_constant"):
        ImuNoiseConfig(tilt_error_time_constant=0.0)
    with pytest.raises(ValueError, match="accel_noise_density"):
        ImuNoiseConfig(accel_noise_density=-1.0)
