"""``EstimatorConfig``: the parameters of :class:`~player.estimation.LinearKalmanFilter`.

Process noise is given as continuous white-noise densities (the discrete variance over one
period ``dt`` is ``density**2 * dt``) and measurement noise as a standard deviation per
sample, all in SI units. ``docs/estimation.md`` relates them to legged_control's
``kalmanFilter`` block, whose numbers are unit-less weights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from models import robot_description as rd

CHI_SQUARE_3_DOF_999 = 16.266  # [-] 99.9 % quantile of the chi-square law with 3 degrees


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Noise, gates and fault bounds of the base state estimator (SI units).

    Attributes:
        gravity: [m/s^2] magnitude of gravity; the world's z axis points up.
        foot_radius: [m] radius of the foot sphere: the states are the spheres' centres, so a
            stance foot's centre is this far above the plate.
        acceleration_noise_density: [m/s^2/sqrt(Hz)] white acceleration noise of the
            process; covers the accelerometer's noise and bias, the orientation error times
            gravity and the model's other errors (nothing estimates the bias).
        position_noise_density: [m/sqrt(s)] random walk of the base position on top of the
            integrated velocity.
        foot_noise_density: [m/sqrt(s)] random walk of a stance foot (micro-slip, rolling
            of the sphere, plate compliance).
        foot_position_noise: [m] standard deviation of one sample of a foot's position
            relative to the base (forward kinematics of the encoders, link compliance).
        foot_velocity_noise: [m/s] standard deviation of one sample of a foot's velocity
            relative to the base (encoder rates through the leg Jacobian, gyro).
        foot_height_noise: [m] standard deviation of a stance foot's height above the
            plate (plate flatness, sinking).
        swing_noise_factor: [-] factor on the variances of a swing foot's process noise
            and of its three measurements: the filter then ignores the foot's kinematics
            and its state follows the base.
        slip_gate: [-] bound on the squared Mahalanobis distance of a stance foot's
            velocity innovation (3 degrees of freedom); a foot past it slips and is treated
            as swing. The default is the 99.9 % quantile.
        slip_release_updates: [-] consecutive updates a foot that failed the slip gate must
            pass it before it is trusted again (in the same stance).
        min_foot_force: [N] a stance foot whose measured normal force is under this is
            treated as swing (only when the update is given foot forces).
        initial_position_std: [m] standard deviation of the base position at reset.
        initial_velocity_std: [m/s] standard deviation of the base velocity at reset.
        initial_foot_std: [m] standard deviation of each foot's position at reset.
        max_position_std: [m] the largest standard deviation of the base position along
            any world axis before the estimate counts as diverged.
        max_velocity_std: [m/s] the same for the base velocity.
        max_covariance_trace: [m^2 + m^2/s^2] bound on the trace of the base's
            position-velocity block of the covariance (a catch-all for numerical blow-up).
        max_dt: [s] the longest period an update may integrate.
    """

    gravity: float = 9.81
    foot_radius: float = rd.FOOT_RADIUS
    acceleration_noise_density: float = 0.3
    position_noise_density: float = 1.0e-3
    foot_noise_density: float = 1.0e-3
    foot_position_noise: float = 5.0e-3
    foot_velocity_noise: float = 0.05
    foot_height_noise: float = 5.0e-3
    swing_noise_factor: float = 1.0e6
    slip_gate: float = CHI_SQUARE_3_DOF_999
    slip_release_updates: int = 20
    min_foot_force: float = 10.0
    initial_position_std: float = 0.01
    initial_velocity_std: float = 0.1
    initial_foot_std: float = 0.01
    max_position_std: float = 1.0
    max_velocity_std: float = 1.0
    max_covariance_trace: float = 10.0
    max_dt: float = 0.1

    def __post_init__(self) -> None:
        positive = {
            "gravity": self.gravity,
            "foot_position_noise": self.foot_position_noise,
            "foot_velocity_noise": self.foot_velocity_noise,
            "foot_height_noise": self.foot_height_noise,
            "slip_gate": self.slip_gate,
            "initial_position_std": self.initial_position_std,
            "initial_velocity_std": self.initial_velocity_std,
            "initial_foot_std": self.initial_foot_std,
            "max_position_std": self.max_position_std,
            "max_velocity_std": self.max_velocity_std,
            "max_covariance_trace": self.max_covariance_trace,
            "max_dt": self.max_dt,
        }
        non_negative = {
            "foot_radius": self.foot_radius,
            "acceleration_noise_density": self.acceleration_noise_density,
            "position_noise_density": self.position_noise_density,
            "foot_noise_density": self.foot_noise_density,
            "min_foot_force": self.min_foot_force,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"EstimatorConfig.{name} must be finite and positive, got {value}")
        for name, value in non_negative.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"EstimatorConfig.{name} must be finite and >= 0, got {value}")
        if self.slip_release_updates < 1:
            raise ValueError(
                "EstimatorConfig.slip_release_updates must be >= 1, got "
                f"{self.slip_release_updates}"
            )
        if not (math.isfinite(self.swing_noise_factor) and self.swing_noise_factor >= 1.0):
            raise ValueError(
                f"EstimatorConfig.swing_noise_factor must be >= 1, got {self.swing_noise_factor}"
            )
