"""The base state estimator on synthetic data: exact kinematics plus noise, pure numpy.

The robot: base at 0.32 m over a plate at height 0, feet (sphere centres) on the plate.
Each scenario gives the true base and feet per tick; the measurements are what the leg
kinematics and the IMU would give: feet in the base frame, their velocity relative to the
base (:math:`J \\dot q = R^\\top (\\dot p_i - v) - \\omega \\times p_i^b`), the specific force
:math:`R^\\top (a - g)`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import pytest

from models.rotations import rotation_from_xyzw
from player.backends.imu_noise import ImuNoiseConfig, ImuNoiseModel
from player.estimation import (
    EstimatorConfig,
    LinearKalmanFilter,
    contact_from,
)
from player.exceptions import EstimatorError

DT = 1e-3  # [s]
GRAVITY = np.array([0.0, 0.0, -9.81])  # [m/s^2]
HEIGHT = 0.32  # [m] base above the plate
STANCE_IN_BASE = np.array(  # [m] nominal feet (sphere centres) in the base frame
    [[0.18, 0.13, -0.30], [0.18, -0.13, -0.30], [-0.18, 0.13, -0.30], [-0.18, -0.13, -0.30]]
)
TROT_OFFSET = (0.0, 0.5, 0.5, 0.0)  # [cycles] FL and RR swing together, then FR and RL
TROT_PERIOD = 0.5  # [s] a stance and a swing
STEP_HEIGHT = 0.05  # [m]
DEFAULT = EstimatorConfig()


def rotation_z(yaw: float) -> np.ndarray:
    """(3, 3) rotation about z by ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Truth:
    """The true state at one tick (world frame unless named)."""

    position: np.ndarray  # (3,) [m] base
    velocity: np.ndarray  # (3,) [m/s] base
    acceleration: np.ndarray  # (3,) [m/s^2] base
    rotation: np.ndarray  # (3, 3) base -> world
    angular_velocity_in_base: np.ndarray  # (3,) [rad/s]
    feet: np.ndarray  # (4, 3) [m] sphere centres
    feet_velocity: np.ndarray  # (4, 3) [m/s]
    contact: np.ndarray  # (4,) bool


Scenario = Callable[[float], Truth]


def standing(yaw: float = 0.3) -> Scenario:
    """Still, four feet down."""
    rotation = rotation_z(yaw)
    position = np.array([0.1, -0.2, HEIGHT])
    feet = position + STANCE_IN_BASE @ rotation.T

    def truth(t: float) -> Truth:
        return Truth(
            position.copy(),
            np.zeros(3),
            np.zeros(3),
            rotation,
            np.zeros(3),
            feet.copy(),
            np.zeros((4, 3)),
            np.ones(4, dtype=bool),
        )

    return truth


def trotting(speed: float = 0.2, yaw: float = 0.3) -> Scenario:
    """Constant velocity ``speed`` [m/s] along the base's x, a trot: feet fixed in stance."""
    rotation = rotation_z(yaw)
    velocity = rotation @ np.array([speed, 0.0, 0.0])
    start = np.array([0.1, -0.2, HEIGHT])

    def foothold(foot: int, cycle: int) -> np.ndarray:
        # Under the nominal foot at the middle of the stance of this cycle.
        middle = (cycle + 0.25 - TROT_OFFSET[foot]) * TROT_PERIOD
        return start + velocity * middle + rotation @ STANCE_IN_BASE[foot]

    def truth(t: float) -> Truth:
        feet, feet_velocity = np.zeros((4, 3)), np.zeros((4, 3))
        contact = np.zeros(4, dtype=bool)
        for i in range(4):
            phase = t / TROT_PERIOD + TROT_OFFSET[i]
            cycle = math.floor(phase)
            u = phase - cycle
            if u < 0.5:
                feet[i], contact[i] = foothold(i, cycle), True
                continue
            w = 2.0 * (u - 0.5)  # swing progress 0 .. 1
            rate = 2.0 / TROT_PERIOD  # dw/dt
            begin, end = foothold(i, cycle), foothold(i, cycle + 1)
            s, ds = 0.5 * (1.0 - math.cos(math.pi * w)), 0.5 * math.pi * math.sin(math.pi * w)
            feet[i] = begin + s * (end - begin)
            feet[i, 2] += STEP_HEIGHT * math.sin(math.pi * w)
            feet_velocity[i] = ds * rate * (end - begin)
            feet_velocity[i, 2] += STEP_HEIGHT * math.pi * math.cos(math.pi * w) * rate
        return Truth(
            start + velocity * t,
            velocity,
            np.zeros(3),
            rotation,
            np.zeros(3),
            feet,
            feet_velocity,
            contact,
        )

    return truth


def turning(yaw_rate: float = 0.4) -> Scenario:
    """Standing feet, the base turning in place about z (legs twisting): exercises omega x p."""
    position = np.array([0.0, 0.0, HEIGHT])
    feet = position + STANCE_IN_BASE

    def truth(t: float) -> Truth:
        return Truth(
            position.copy(),
            np.zeros(3),
            np.zeros(3),
            rotation_z(yaw_rate * t),
            np.array([0.0, 0.0, yaw_rate]),
            feet.copy(),
            np.zeros((4, 3)),
            np.ones(4, dtype=bool),
        )

    return truth


@dataclass(frozen=True)
class Noise:
    """Measurement imperfections of the synthetic sensors."""

    foot_position: float = 5e-4  # [m] per sample
    foot_velocity: float = 5e-3  # [m/s] per sample
    acceleration: float = 0.02  # [m/s^2] per sample
    acceleration_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m/s^2] base frame


@dataclass
class Inputs:
    """One update's arguments."""

    rotation: np.ndarray
    acceleration: np.ndarray
    angular_velocity: np.ndarray
    feet_in_base: np.ndarray
    feet_velocity: np.ndarray
    contact: np.ndarray


def measure(truth: Truth, noise: Noise, rng: np.random.Generator) -> Inputs:
    """What the IMU and the leg kinematics report for ``truth``."""
    R, w = truth.rotation, truth.angular_velocity_in_base
    feet_in_base = (truth.feet - truth.position) @ R  # rows R^T (p_i - p)
    feet_velocity = (truth.feet_velocity - truth.velocity) @ R - np.cross(w, feet_in_base)
    acceleration = R.T @ (truth.acceleration - GRAVITY) + np.array(noise.acceleration_bias)
    return Inputs(
        R,
        acceleration + noise.acceleration * rng.standard_normal(3),
        w.copy(),
        feet_in_base + noise.foot_position * rng.standard_normal((4, 3)),
        feet_velocity + noise.foot_velocity * rng.standard_normal((4, 3)),
        truth.contact.copy(),
    )


@dataclass
class Run:
    """Errors of one run, per tick."""

    position_error: np.ndarray  # (n, 3) [m] estimate - truth
    velocity_error: np.ndarray  # (n, 3) [m/s]
    estimator: LinearKalmanFilter


def run(
    scenario: Scenario,
    duration: float,
    noise: Noise = Noise(),
    config: EstimatorConfig = DEFAULT,
    seed: int = 0,
    plate_height: float | np.ndarray | None = 0.0,
    corrupt: Callable[[float, Inputs], None] | None = None,
    estimator: LinearKalmanFilter | None = None,
    start: float = 0.0,
) -> Run:
    """Run the filter over ``scenario`` from ``start`` for ``duration`` [s]."""
    rng = np.random.default_rng(seed)
    if estimator is None:
        estimator = LinearKalmanFilter(config)
        first = scenario(start)
        estimator.reset(first.position, first.velocity, first.feet)
    steps = round(duration / DT)
    position_error, velocity_error = np.zeros((steps, 3)), np.zeros((steps, 3))
    for k in range(steps):
        t = start + (k + 1) * DT
        truth = scenario(t)
        inputs = measure(truth, noise, rng)
        if corrupt is not None:
            corrupt(t, inputs)
        estimator.update(
            DT,
            inputs.rotation,
            inputs.acceleration,
            inputs.angular_velocity,
            inputs.feet_in_base,
            inputs.feet_velocity,
            inputs.contact,
            plate_height,
        )
        position_error[k] = estimator.position_base_in_world - truth.position
        velocity_error[k] = estimator.velocity_base_in_world - truth.velocity
    return Run(position_error, velocity_error, estimator)


def largest(errors: np.ndarray) -> float:
    """The largest error norm of a (n, 3) series."""
    return float(np.linalg.norm(errors, axis=1).max())


def test_standing_still_holds_position_within_a_millimetre() -> None:
    result = run(standing(), 10.0)
    assert largest(result.position_error) < 1e-3
    assert largest(result.velocity_error) < 1e-2
    assert np.sqrt(np.mean(result.velocity_error**2)) < 2e-3  # noise, no bias
    assert np.linalg.norm(result.velocity_error.mean(axis=0)) < 5e-4
    assert np.all(result.estimator.slip_rejections <= 20)  # the gate's 0.1 % false alarms


def test_turning_in_place_uses_the_gyro() -> None:
    """The legs twist under a turning base: without omega x p the velocity would be off."""
    result = run(turning(0.4), 5.0)
    assert largest(result.position_error) < 2e-3
    assert largest(result.velocity_error[500:]) < 1e-2


def test_trotting_at_constant_velocity() -> None:
    result = run(trotting(0.2), 10.0)
    assert largest(result.velocity_error[500:]) < 1e-2  # after the first 0.5 s
    assert largest(result.position_error) < 5e-3
    assert result.estimator.slip_rejections.sum() < 50


def test_accelerometer_bias_is_corrected_by_the_kinematics() -> None:
    """A 0.05 m/s^2 bias on each axis: the legs hold the estimate, the bias adds < 1 mm."""
    clean = run(trotting(0.2), 10.0)
    biased = run(trotting(0.2), 10.0, Noise(acceleration_bias=(0.05, -0.05, 0.05)))
    assert largest(biased.velocity_error[500:]) < 1e-2
    assert largest(biased.position_error) < 2e-3
    assert largest(biased.position_error - clean.position_error) < 1e-3


def test_trotting_on_the_imu_models_readings() -> None:
    """The IMU error model's defaults (20 mg offset, 1.5 deg tilt error, heading drift) on
    the orientation, rate and force: the estimate stays within centimetres over 10 s."""
    imu = ImuNoiseModel(ImuNoiseConfig(), seed=0)

    def imu_readings(t: float, inputs: Inputs) -> None:
        R = inputs.rotation
        yaw = math.atan2(R[1, 0], R[0, 0])  # the scenarios only turn about z
        quaternion = np.array([0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)])
        measured, gyro, accel = imu.apply(
            quaternion, inputs.angular_velocity, inputs.acceleration, DT
        )
        inputs.rotation = rotation_from_xyzw(measured)
        inputs.angular_velocity, inputs.acceleration = gyro, accel

    result = run(trotting(0.2), 10.0, Noise(acceleration=0.0), corrupt=imu_readings)
    assert largest(result.position_error) < 3e-2
    assert largest(result.velocity_error[500:]) < 3e-2
    assert np.sqrt(np.mean(result.velocity_error[500:] ** 2)) < 1e-2
    assert result.estimator.slip_rejections.sum() < 50


def test_slipping_stance_foot_is_rejected() -> None:
    """FL slides at 0.3 m/s in the world while scheduled in stance with nominal force."""
    result = run(sliding(0.3, 1.0), 3.0)
    estimator = result.estimator
    assert estimator.slip_rejections[0] > 1990  # every tick of the 2 s slide
    assert estimator.slip_rejections[1:].max() < 10
    assert largest(result.velocity_error) < 2e-2
    assert largest(result.position_error) < 3e-3


def sliding(speed: float, begin: float, end: float = math.inf) -> Scenario:
    """Standing, FL sliding along world x at ``speed`` [m/s] from ``begin`` to ``end`` [s]."""
    base = standing()
    slip = np.array([speed, 0.0, 0.0])

    def scenario(t: float) -> Truth:
        truth = base(t)
        truth.feet[0] += slip * (min(t, end) - begin) if t > begin else 0.0
        if begin < t < end:
            truth.feet_velocity[0] = slip
        return truth

    return scenario


def test_a_slip_the_filter_once_trusted_cannot_hide() -> None:
    """0.1 m/s against a 0.02 m/s velocity noise: just past the gate, so noise lets the foot
    through now and then. Trusted once, it would pull the velocity its way and pass from
    then on; held out until it passes 20 updates in a row, it stays out."""
    config = EstimatorConfig(foot_velocity_noise=0.02)
    result = run(sliding(0.1, 1.0), 3.0, Noise(foot_velocity=0.01), config)
    assert result.estimator.slip_rejections[0] > 1900
    assert largest(result.velocity_error) < 2e-2
    assert largest(result.position_error) < 3e-3


def test_a_foot_that_stops_slipping_is_trusted_again() -> None:
    result = run(sliding(0.3, 1.0, 1.5), 3.0)
    estimator = result.estimator
    assert 500 <= estimator.slip_rejections[0] < 500 + 2 * 20
    assert estimator.trusted.tolist() == [True] * 4
    truth = sliding(0.3, 1.0, 1.5)(3.0)
    assert np.abs(estimator.position_feet_in_world[0] - truth.feet[0]).max() < 5e-3
    assert largest(result.position_error) < 3e-3


def test_a_foot_pressing_too_little_is_treated_as_swing() -> None:
    config = EstimatorConfig()
    estimator = LinearKalmanFilter(config)
    truth = standing()(0.0)
    estimator.reset(truth.position, truth.velocity, truth.feet)
    rng = np.random.default_rng(1)
    force = np.array([2.0, 40.0, 40.0, 40.0])  # [N] FL barely touches
    for _ in range(2000):
        inputs = measure(truth, Noise(), rng)
        inputs.feet_in_base[0] = rng.uniform(-1.0, 1.0, 3)  # and its kinematics are garbage
        inputs.feet_velocity[0] = rng.uniform(-5.0, 5.0, 3)
        estimator.update(
            DT,
            inputs.rotation,
            inputs.acceleration,
            inputs.angular_velocity,
            inputs.feet_in_base,
            inputs.feet_velocity,
            inputs.contact,
            0.0,
            foot_force=force,
        )
    assert estimator.force_rejections.tolist() == [2000, 0, 0, 0]
    assert estimator.trusted.tolist() == [False, True, True, True]
    assert np.linalg.norm(estimator.position_base_in_world - truth.position) < 1e-3
    assert np.linalg.norm(estimator.velocity_base_in_world) < 5e-3


def test_contact_from_ands_schedule_and_force() -> None:
    scheduled = np.array([True, True, False, False])
    force = np.array([30.0, 5.0, 30.0, 5.0])
    assert contact_from(scheduled, force, 10.0).tolist() == [True, False, False, False]


def test_swing_foot_with_garbage_kinematics_does_not_disturb_the_base() -> None:
    rng = np.random.default_rng(7)

    def garbage(t: float, inputs: Inputs) -> None:
        inputs.contact[3] = False
        inputs.feet_in_base[3] = rng.uniform(-2.0, 2.0, 3)
        inputs.feet_velocity[3] = rng.uniform(-20.0, 20.0, 3)

    def lifted(t: float, inputs: Inputs) -> None:
        inputs.contact[3] = False

    clean = run(standing(), 5.0, seed=3, corrupt=lifted)
    dirty = run(standing(), 5.0, seed=3, corrupt=garbage)
    assert largest(dirty.position_error) < 1e-3
    assert largest(dirty.velocity_error) < 5e-3
    assert largest(dirty.position_error - clean.position_error) < 1e-4
    assert dirty.estimator.slip_rejections[3] == 0  # a swing foot is not a slip


def test_swing_foot_state_follows_the_base() -> None:
    """Trotting, each swing foot's estimate tracks its (true) kinematics."""
    result = run(trotting(0.2), 2.0)
    estimator = result.estimator
    truth = trotting(0.2)(2.0)
    assert np.abs(estimator.position_feet_in_world - truth.feet).max() < 1e-2


def test_anchor_removes_the_drift_of_biased_odometry() -> None:
    """10 s of trotting with a biased accelerometer (the IMU model's 20 mg zero-g offset)
    and legs that read strides 3 % long (link lengths, the foot sphere's rolling) drift the
    base by centimetres; a fix at the truth brings the error under 2 mm, and the feet move
    along."""
    biased = Noise(acceleration_bias=(0.2, -0.2, 0.0))

    def long_strides(t: float, inputs: Inputs) -> None:
        inputs.feet_in_base[:, 0] *= 1.03
        inputs.feet_velocity[:, 0] *= 1.03

    result = run(trotting(0.2), 10.0, biased, corrupt=long_strides)
    drift = float(np.linalg.norm(result.position_error[-1, :2]))
    assert drift > 2e-2
    estimator = result.estimator
    truth = trotting(0.2)(10.0)
    distance = estimator.anchor(truth.position[:2], covariance=1e-8)  # (0.1 mm)^2
    assert distance > 13.8  # past chi-square(2)'s 99.9 %: the fix disagrees
    assert np.linalg.norm(estimator.position_base_in_world[:2] - truth.position[:2]) < 2e-3
    stance = truth.contact
    feet_error = estimator.position_feet_in_world[stance, :2] - truth.feet[stance, :2]
    assert np.abs(feet_error).max() < 1e-2  # the feet moved with the base (3 % of a leg)
    # And the estimate carries on from there, drifting again at the same slow rate.
    after = run(trotting(0.2), 1.0, biased, estimator=estimator, start=10.0, corrupt=long_strides)
    assert largest(after.position_error) < 0.3 * drift


def test_anchor_in_three_dimensions_with_a_full_covariance() -> None:
    estimator = LinearKalmanFilter()
    truth = standing()(0.0)
    estimator.reset(truth.position + 0.02, truth.velocity, truth.feet)
    fix = truth.position
    estimator.anchor(fix, np.diag([1e-8, 1e-8, 1e-8]))
    assert np.linalg.norm(estimator.position_base_in_world - fix) < 1e-3
    with pytest.raises(ValueError, match="positive definite"):
        estimator.anchor(fix, -np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        estimator.anchor(fix, np.eye(2))


@pytest.mark.parametrize(
    "name",
    [
        "rotation_base_to_world",
        "acceleration_imu_in_base",
        "angular_velocity_in_base",
        "position_feet_in_base",
        "velocity_feet_from_joints_in_base",
        "plate_height",
        "foot_force",
    ],
)
def test_nan_input_raises_naming_it(name: str) -> None:
    estimator = LinearKalmanFilter()
    truth = standing()(0.0)
    estimator.reset(truth.position, truth.velocity, truth.feet)
    inputs = measure(truth, Noise(), np.random.default_rng(0))
    arguments: dict[str, object] = {
        "rotation_base_to_world": inputs.rotation.copy(),
        "acceleration_imu_in_base": inputs.acceleration,
        "angular_velocity_in_base": np.zeros(3),  # zeros: a NaN here meets 0 * NaN
        "position_feet_in_base": inputs.feet_in_base,
        "velocity_feet_from_joints_in_base": inputs.feet_velocity,
        "contact": inputs.contact,
        "plate_height": np.zeros(4),
        "foot_force": np.full(4, 40.0),
    }
    value = arguments[name]
    assert isinstance(value, np.ndarray)
    value.flat[-1] = math.nan
    state = estimator.state.copy()
    with pytest.raises(EstimatorError, match=name):
        estimator.update(DT, **arguments)  # type: ignore[arg-type]
    assert np.array_equal(estimator.state, state)  # rejected before touching the state


def test_bad_period_and_update_before_reset_raise() -> None:
    estimator = LinearKalmanFilter()
    truth = standing()(0.0)
    inputs = measure(truth, Noise(), np.random.default_rng(0))
    arguments = (
        inputs.rotation,
        inputs.acceleration,
        inputs.angular_velocity,
        inputs.feet_in_base,
        inputs.feet_velocity,
        inputs.contact,
    )
    with pytest.raises(EstimatorError, match="before reset"):
        estimator.update(DT, *arguments)
    estimator.reset(truth.position, truth.velocity, truth.feet)
    for dt in (0.0, -DT, math.nan, 1.0):
        with pytest.raises(EstimatorError, match="dt"):
            estimator.update(dt, *arguments)
    with pytest.raises(EstimatorError, match="position_feet_in_world"):
        estimator.reset(truth.position, truth.velocity, np.full((4, 3), math.inf))


def test_diverging_covariance_raises_naming_it() -> None:
    """No foot down: nothing observes the base, its covariance grows past the bounds."""

    def airborne(t: float, inputs: Inputs) -> None:
        inputs.contact[:] = False

    config = EstimatorConfig(max_position_std=0.05)
    with pytest.raises(EstimatorError, match="base position diverged"):
        run(standing(), 5.0, config=config, corrupt=airborne)
    config = EstimatorConfig(max_velocity_std=0.2, max_position_std=10.0)
    with pytest.raises(EstimatorError, match="base velocity diverged"):
        run(standing(), 5.0, config=config, corrupt=airborne)
    config = EstimatorConfig(max_covariance_trace=1e-2, max_position_std=10.0)
    with pytest.raises(EstimatorError, match="trace"):
        run(standing(), 5.0, config=config, corrupt=airborne)


def test_per_foot_plate_heights() -> None:
    """Rear feet on a plate 5 cm higher: one height per foot keeps the base height right."""
    step = np.array([0.0, 0.0, 0.05, 0.05])  # [m] plate under each foot
    base = standing(yaw=0.0)

    def on_a_step(t: float) -> Truth:
        truth = base(t)
        truth.feet[:, 2] += step
        return truth

    result = run(on_a_step, 2.0, plate_height=step)
    assert largest(result.position_error) < 1e-3


def test_reset_moves_the_estimate_into_a_new_frame() -> None:
    result = run(standing(), 1.0)
    estimator = result.estimator
    shift = np.array([1.0, -2.0, 0.5])
    truth = standing()(1.0)
    estimator.reset(truth.position + shift, truth.velocity, truth.feet + shift)
    moved = run(
        lambda t: _shifted(standing()(t), shift),
        1.0,
        estimator=estimator,
        start=1.0,
        plate_height=0.5,
    )
    assert largest(moved.position_error) < 1e-3


def _shifted(truth: Truth, shift: np.ndarray) -> Truth:
    return replace(truth, position=truth.position + shift, feet=truth.feet + shift)


def test_config_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="foot_velocity_noise"):
        EstimatorConfig(foot_velocity_noise=0.0)
    with pytest.raises(ValueError, match="swing_noise_factor"):
        EstimatorConfig(swing_noise_factor=0.5)


def test_update_cost_micro_benchmark() -> None:
    """Prints the cost of one update (no assertion: timing depends on the machine)."""
    scenario = trotting(0.2)
    rng = np.random.default_rng(0)
    ticks = [measure(scenario(k * DT), Noise(), rng) for k in range(1, 501)]
    estimator = LinearKalmanFilter()
    first = scenario(0.0)
    estimator.reset(first.position, first.velocity, first.feet)
    force = np.full(4, 40.0)
    best = math.inf
    for _ in range(5):
        begin = time.perf_counter()
        for inputs in ticks:
            estimator.update(
                DT,
                inputs.rotation,
                inputs.acceleration,
                inputs.angular_velocity,
                inputs.feet_in_base,
                inputs.feet_velocity,
                inputs.contact,
                0.0,
                force,
            )
        best = min(best, (time.perf_counter() - begin) / len(ticks))
    print(f"\nLinearKalmanFilter.update: {best * 1e6:.1f} us per update (best of 5 x 500)")
