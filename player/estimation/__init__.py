"""State estimation of the A1's base (paper's state estimator; no simulator needed).

``LinearKalmanFilter`` -- base position and velocity in the world, and the four feet, from
the IMU (its orientation, gyro and accelerometer) and the legs' forward kinematics, after
Bledt et al. 2018 (MIT Cheetah 3) and legged_control::

    estimator = LinearKalmanFilter(EstimatorConfig())
    estimator.reset(position_base_in_world, velocity_base_in_world, position_feet_in_world)
    estimator.update(dt, rotation_base_to_world, acceleration_imu_in_base,
                     angular_velocity_in_base, position_feet_in_base,
                     velocity_feet_from_joints_in_base,
                     contact=contact_from(scheduled, foot_force, 20.0),
                     plate_height=0.0, foot_force=foot_force)
    estimator.position_base_in_world, estimator.velocity_base_in_world
    estimator.anchor(manway_fix_xy, covariance=1e-4)   # a position fix from perception

``EstimatedStateSource`` -- the :class:`~player.backends.StateSource` that runs it on
the measurements (legs, IMU, the contact plan), with the manway fix (:func:`rigid_fit_2d`).
The IMU's error model for the simulator is :mod:`player.backends.imu_noise`.
``docs/estimation.md`` gives the choices and the figures' sources.
"""

from player.estimation.estimated_state_source import (
    ContactPlan,
    EstimatedStateSource,
    StartPose,
)
from player.estimation.estimator_config import CHI_SQUARE_3_DOF_999, EstimatorConfig
from player.estimation.linear_kalman_filter import LinearKalmanFilter, contact_from
from player.estimation.rigid_fit import rigid_fit_2d

__all__ = [
    "CHI_SQUARE_3_DOF_999",
    "ContactPlan",
    "EstimatedStateSource",
    "StartPose",
    "rigid_fit_2d",
    "EstimatorConfig",
    "LinearKalmanFilter",
    "contact_from",
]
