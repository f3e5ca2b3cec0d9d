r"""``ImuNoiseModel``: what the A1's trunk IMU does to the true orientation, rate and force.

The A1 has a 6-axis IMU (gyroscope and accelerometer, no magnetometer) whose own filter
reports the orientation; its heading drifts (Unitree, unitree_legged_sdk issue #38). Its
chip is not published, so the sensor figures are those of a Bosch BMI088, a 6-axis MEMS
IMU made for robots and drones, and the orientation filter's those of a 6-axis fusion
(the CEVA BNO080's "game rotation vector"); ``docs/estimation.md`` gives the sources and the
A1 figures they were compared with. Per call, over a period :math:`\Delta t`, with
:math:`n \sim \mathcal N(0, I)` fresh each time:

1. **Bias random walk** (gyro :math:`b_\omega`, accelerometer :math:`b_f`), from an
   initial draw :math:`b(0) \sim \mathcal N(0, \sigma_{b0}^2 I)`:

   .. math:: b \leftarrow b + \sigma_{bw} \sqrt{\Delta t}\, n

2. **Rate and specific force** (base frame), white noise of density :math:`\sigma`:

   .. math:: \tilde\omega = \omega + b_\omega + \frac{\sigma_\omega}{\sqrt{\Delta t}} n,
             \qquad \tilde f = f + b_f + \frac{\sigma_f}{\sqrt{\Delta t}} n

3. **Orientation** from the IMU's filter: a tilt error :math:`\epsilon` (2,) about the
   world's x and y axes, first-order Gauss-Markov of standard deviation :math:`\sigma_t`
   and time constant :math:`\tau` (exactly discretised, :math:`\phi = e^{-\Delta t/\tau}`),
   and a heading error :math:`\psi` that drifts at a constant rate :math:`\dot\psi \sim
   \mathcal N(0, \sigma_{\dot\psi}^2)` drawn once, plus the integrated gyro noise:

   .. math:: \epsilon \leftarrow \phi\,\epsilon + \sigma_t \sqrt{1 - \phi^2}\, n, \qquad
             \psi \leftarrow \psi + \dot\psi\,\Delta t + \sigma_\psi \sqrt{\Delta t}\, n,
             \qquad \tilde q = \exp\!\big((\epsilon_x, \epsilon_y, \psi)\big) \otimes q

   (the error rotation acts in the world frame, :math:`\tilde R = R_\epsilon R`; the
   result keeps the input's norm).

Quaternions are pinocchio's (x, y, z, w). The random draws come from one seeded ``numpy``
generator (same seed and calls, same readings).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from player.exceptions import SensorError

STANDARD_GRAVITY = 9.80665  # [m/s^2] g_0, by which data sheets convert "g"
_DEGREE = math.pi / 180.0  # [rad]

# Bosch BMI088 data sheet (BST-BMI088-DS001), gyroscope: rate noise density 0.014 deg/s/sqrt(Hz)
# typ. (quoted as rev. 1.9, table 5, in several public projects; the same figure as the
# BMI055's in the Bosch comparison tables).
BMI088_GYRO_NOISE_DENSITY = 0.014 * _DEGREE  # [rad/s/sqrt(Hz)] 2.44e-4
# BMI088 data sheet, accelerometer: output noise density 175 ug/sqrt(Hz) typ. (as quoted in
# public BMI088 simulations; a MATLAB one uses 190 ug/sqrt(Hz), the noisier axis).
BMI088_ACCEL_NOISE_DENSITY = 175e-6 * STANDARD_GRAVITY  # [m/s^2/sqrt(Hz)] 1.72e-3
# BMI088 data sheet, accelerometer: zero-g offset 20 mg typ.
BMI088_ACCEL_ZERO_G_OFFSET = 20e-3 * STANDARD_GRAVITY  # [m/s^2] 0.196
# BMI088 data sheet, gyroscope: zero-rate offset 1 deg/s typ. (offset cancellation off) and
# its temperature coefficient 0.015 deg/s/K.
BMI088_GYRO_ZERO_RATE_OFFSET = 1.0 * _DEGREE  # [rad/s]
BMI088_GYRO_OFFSET_TEMPERATURE_COEFFICIENT = 0.015 * _DEGREE  # [rad/s/K]
# ASSUMED: the residual gyro offset after the stand-still calibration a 6-axis attitude
# filter does at power-on (it cannot otherwise hold its heading): what the data sheet's
# temperature coefficient gives for ~7 K of warming since, 0.1 deg/s.
GYRO_INITIAL_BIAS_STD = 0.1 * _DEGREE  # [rad/s]
# Cerberus (Yang et al., ICRA 2023) config/a1_config/hardware_a1_vilo_config.yaml, tuned on
# the A1's own IMU (/hardware_a1/imu): gyr_w 2e-4, acc_w 4e-4 (bias random walks; its white
# noises, acc_n 0.9 and gyr_n 0.05, are inflated to absorb the walking trunk's vibration,
# which a simulator produces itself).
A1_GYRO_BIAS_RANDOM_WALK = 2.0e-4  # [rad/s^2/sqrt(Hz)]
A1_ACCEL_BIAS_RANDOM_WALK = 4.0e-4  # [m/s^3/sqrt(Hz)]
# CEVA BNO080/BNO085 data sheet, game rotation vector (gyro + accelerometer fusion, no
# magnetometer, like the A1's): heading drift 0.5 deg/min; gravity angle error 1.5 deg,
# taken as the RMS tilt, so 1.5 / sqrt(2) deg on each of the two tilt axes.
# (Listed in the ZIOCC/Qwiic_BNO080 README; IHMC measured ~1 deg/min on Atlas's IMU,
# ihmc-open-robotics-software issue #21.)
SIX_AXIS_YAW_DRIFT_RATE = 0.5 * _DEGREE / 60.0  # [rad/s] 1.45e-4
SIX_AXIS_TILT_ERROR_STD = 1.5 * _DEGREE / math.sqrt(2.0)  # [rad] per axis, 0.0185
# ASSUMED: the correlation time of the tilt error, that of a complementary filter's gravity
# correction (the data sheet gives none).
TILT_ERROR_TIME_CONSTANT = 1.0  # [s]


@dataclass(frozen=True, slots=True)
class ImuNoiseConfig:
    """The IMU's imperfections (SI units); :meth:`noiseless` is the ideal sensor.

    Attributes:
        gyro_noise_density: [rad/s/sqrt(Hz)] gyroscope white noise.
        accel_noise_density: [m/s^2/sqrt(Hz)] accelerometer white noise.
        gyro_bias_random_walk: [rad/s^2/sqrt(Hz)] gyroscope bias diffusion.
        accel_bias_random_walk: [m/s^3/sqrt(Hz)] accelerometer bias diffusion.
        gyro_initial_bias_std: [rad/s] standard deviation of the gyro bias at start.
        accel_initial_bias_std: [m/s^2] standard deviation of the accelerometer bias at
            start.
        tilt_error_std: [rad] standard deviation of the orientation's error about each of
            the world's horizontal axes.
        tilt_error_time_constant: [s] correlation time of that error.
        yaw_drift_rate_std: [rad/s] standard deviation of the heading's constant drift
            rate (one draw per model).
        yaw_random_walk: [rad/sqrt(s)] random walk of the heading on top of the drift
            (by default the gyro's white noise integrated, its angle random walk).
    """

    gyro_noise_density: float = BMI088_GYRO_NOISE_DENSITY
    accel_noise_density: float = BMI088_ACCEL_NOISE_DENSITY
    gyro_bias_random_walk: float = A1_GYRO_BIAS_RANDOM_WALK
    accel_bias_random_walk: float = A1_ACCEL_BIAS_RANDOM_WALK
    gyro_initial_bias_std: float = GYRO_INITIAL_BIAS_STD
    accel_initial_bias_std: float = BMI088_ACCEL_ZERO_G_OFFSET
    tilt_error_std: float = SIX_AXIS_TILT_ERROR_STD
    tilt_error_time_constant: float = TILT_ERROR_TIME_CONSTANT
    yaw_drift_rate_std: float = SIX_AXIS_YAW_DRIFT_RATE
    yaw_random_walk: float = BMI088_GYRO_NOISE_DENSITY

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(
                    f"ImuNoiseConfig.{field.name} must be finite and >= 0, got {value}"
                )
        if self.tilt_error_time_constant <= 0.0:
            raise ValueError(
                "ImuNoiseConfig.tilt_error_time_constant must be positive, got "
                f"{self.tilt_error_time_constant}"
            )

    @classmethod
    def noiseless(cls) -> ImuNoiseConfig:
        """The ideal IMU: every reading is the truth."""
        zero = {f.name: 0.0 for f in fields(cls) if f.name != "tilt_error_time_constant"}
        return replace(cls(), **zero)


class ImuNoiseModel:
    """Turns the true IMU quantities into sensor-like readings, one period per call.

    Args:
        config: the IMU's imperfections.
        seed: seed of the random generator (same seed, same readings).

    Attributes:
        gyro_bias: (3,) [rad/s] the gyroscope's current bias, base frame.
        accel_bias: (3,) [m/s^2] the accelerometer's current bias, base frame.
        tilt_error: (2,) [rad] the orientation's current error about world x and y.
        yaw_error: [rad] the orientation's current error about world z.
        yaw_drift_rate: [rad/s] this model's constant heading drift.
    """

    def __init__(self, config: ImuNoiseConfig = ImuNoiseConfig(), seed: int = 0) -> None:
        self.config = config
        self.rng = np.random.default_rng(seed)
        start = self.rng.standard_normal(9)
        self.gyro_bias = config.gyro_initial_bias_std * start[0:3]
        self.accel_bias = config.accel_initial_bias_std * start[3:6]
        self.tilt_error = config.tilt_error_std * start[6:8]
        self.yaw_error = 0.0
        self.yaw_drift_rate = config.yaw_drift_rate_std * float(start[8])

    def apply(
        self,
        true_quaternion_xyzw: np.ndarray,
        true_gyro_in_base: np.ndarray,
        true_accel_in_base: np.ndarray,
        dt: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The readings of one period ``dt`` [s]: (quaternion xyzw, gyro, accelerometer).

        Args:
            true_quaternion_xyzw: (4,) the base's true orientation in the world.
            true_gyro_in_base: (3,) [rad/s] the base's true angular velocity, base frame.
            true_accel_in_base: (3,) [m/s^2] the true specific force (acceleration minus
                gravity), base frame.
            dt: [s] the sampling period (> 0), which scales the white noise and the walks.

        Returns:
            New arrays: the orientation (4,) xyzw, the rate (3,) [rad/s], the specific
            force (3,) [m/s^2].

        Raises:
            SensorError: an input has the wrong shape or is not finite, or ``dt <= 0``.
        """
        quaternion = self._checked("true_quaternion_xyzw", true_quaternion_xyzw, 4)
        gyro = self._checked("true_gyro_in_base", true_gyro_in_base, 3)
        accel = self._checked("true_accel_in_base", true_accel_in_base, 3)
        if not (math.isfinite(dt) and dt > 0.0):
            raise SensorError(f"IMU noise model: the period dt must be positive, got {dt}")
        config = self.config
        n = self.rng.standard_normal(15)
        root_dt = math.sqrt(dt)
        self.gyro_bias += (config.gyro_bias_random_walk * root_dt) * n[0:3]
        self.accel_bias += (config.accel_bias_random_walk * root_dt) * n[3:6]
        gyro = gyro + self.gyro_bias + (config.gyro_noise_density / root_dt) * n[6:9]
        accel = accel + self.accel_bias + (config.accel_noise_density / root_dt) * n[9:12]
        phi = math.exp(-dt / config.tilt_error_time_constant)
        self.tilt_error *= phi
        self.tilt_error += (config.tilt_error_std * math.sqrt(1.0 - phi * phi)) * n[12:14]
        self.yaw_error += self.yaw_drift_rate * dt + config.yaw_random_walk * root_dt * float(n[14])
        ex, ey = self.tilt_error.tolist()
        error = _quaternion_from_rotation_vector(ex, ey, self.yaw_error)
        return _multiply(error, quaternion.tolist()), gyro, accel

    @staticmethod
    def _checked(name: str, value: np.ndarray, size: int) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.shape != (size,):
            raise SensorError(f"IMU noise model: {name} has shape {array.shape}, not ({size},)")
        if not math.isfinite(float(array.sum())):  # a NaN or inf makes the sum non-finite
            raise SensorError(f"IMU noise model: {name} is not finite")
        return array


def _quaternion_from_rotation_vector(x: float, y: float, z: float) -> tuple[float, ...]:
    """Unit quaternion (x, y, z, w) of the rotation by the vector (x, y, z) [rad]."""
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        return (0.5 * x, 0.5 * y, 0.5 * z, 1.0)  # exact to first order, identity at zero
    scale = math.sin(0.5 * angle) / angle
    return (scale * x, scale * y, scale * z, math.cos(0.5 * angle))


def _multiply(a: tuple[float, ...], b: list[float]) -> np.ndarray:
    """Hamilton product a * b of quaternions (x, y, z, w): the rotation R(a) R(b)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )
