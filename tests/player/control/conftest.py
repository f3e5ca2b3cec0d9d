"""Shared fixtures: one robot model and random standing states."""

import numpy as np
import pinocchio as pin
import pytest

from models.robot_model import RobotModel


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel()


def random_standing_state(
    robot: RobotModel, rng: np.random.Generator, speed: float = 0.2
) -> tuple[np.ndarray, np.ndarray]:
    """A standing configuration with perturbed joints and base attitude, and a random v."""
    q = robot.standing_configuration(x=rng.uniform(-0.3, 0.3), yaw=rng.uniform(-np.pi, np.pi))
    q[7:] += rng.uniform(-0.15, 0.15, robot.nq - 7)
    rpy = rng.uniform(-0.1, 0.1, 3)
    rotation = pin.Quaternion(q[3:7]).toRotationMatrix() @ pin.utils.rpyToMatrix(*rpy)
    q[3:7] = pin.Quaternion(rotation).coeffs()
    q[7:] = np.clip(q[7:], robot.q_lower, robot.q_upper)
    v = rng.normal(0.0, speed, robot.nv)
    return q, v
