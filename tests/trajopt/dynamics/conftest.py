"""Shared fixtures: the robot, its CasADi dynamics (built once) and 50 random states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from models import RobotModel
from trajopt.dynamics import RobotDynamics

N_STATES = 50
TOLERANCE = 1e-8  # max absolute error against pinocchio


@dataclass(frozen=True, slots=True)
class RandomState:
    """A configuration, velocity, acceleration and increment drawn at random."""

    q: np.ndarray  # (nq,) [m, -, rad or m]
    v: np.ndarray  # (nv,) [m/s, rad/s]
    a: np.ndarray  # (nv,) [m/s^2, rad/s^2]
    dt: float  # [s] step used with integrate(q, v dt)


def random_configuration(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    """Random base pose (unit quaternion uniform on S^3), joints uniform in their limits."""
    q = np.zeros(robot.nq)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    lower = np.maximum(robot.q_lower, -np.pi)  # the passive wheel: within +-pi
    upper = np.minimum(robot.q_upper, np.pi)
    q[7:] = rng.uniform(lower, upper)
    return q


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="session")
def dynamics(robot: RobotModel) -> RobotDynamics:
    return RobotDynamics.from_robot_model(robot)


@pytest.fixture(scope="session")
def states(robot: RobotModel) -> list[RandomState]:
    rng = np.random.default_rng(20261212)
    return [
        RandomState(
            q=random_configuration(robot, rng),
            v=rng.normal(scale=2.0, size=robot.nv),
            a=rng.normal(scale=5.0, size=robot.nv),
            dt=float(rng.uniform(0.0, 0.3)),
        )
        for _ in range(N_STATES)
    ]


def as_array(x) -> np.ndarray:
    """A CasADi DM as a numpy array, vectors flattened."""
    array = np.array(x)
    return array.ravel() if array.ndim == 2 and 1 in array.shape else array
