"""Synthetic trajectories (never real transitions) built in memory for the library tests."""

from __future__ import annotations

import math

import numpy as np
import pytest

from library import (
    CONTACT_NAMES,
    ContactPhase,
    ContactSchedule,
    SolverReport,
    Trajectory,
    TrajectoryMetadata,
)
from models import RobotModel, default_column

YAW_RATE = 0.7  # [rad/s] of the synthetic base rotation about z
BASE_VELOCITY = np.array([0.3, -0.1, -0.5])  # [m/s] of the synthetic base in the manway frame


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="session")
def column():
    return default_column()


def synthetic_trajectory(
    robot: RobotModel,
    column,
    name: str = "down",
    n: int = 21,
    duration: float = 2.0,
    t0: float = 0.0,
) -> Trajectory:
    """An analytic motion on a non-uniform grid: everything linear in t, yaw at a constant rate.

    Base position p(t) = p0 + BASE_VELOCITY t, yaw(t) = YAW_RATE t, joints linear, tau and
    contact forces linear; the schedule has three phases (four feet, front feet + wheel,
    four feet).
    """
    rng = np.random.default_rng(7)
    steps = rng.uniform(0.5, 1.5, n - 1)
    t = t0 + np.concatenate([[0.0], np.cumsum(steps)]) * duration / steps.sum()
    t[-1] = t0 + duration
    s = (t - t0)[:, None]
    q = np.zeros((n, robot.nq))
    q[:, :3] = np.array([-0.4, 0.0, 0.35]) + BASE_VELOCITY * s
    yaw = YAW_RATE * (t - t0)
    q[:, 3:7] = np.stack([0 * yaw, 0 * yaw, np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
    joints0 = robot.standing_joints()
    joint_rates = rng.uniform(-0.2, 0.2, robot.nq - 7)
    q[:, 7:] = joints0 + joint_rates * s
    v = np.zeros((n, robot.nv))
    v[:, 6:] = joint_rates
    v[:, 5] = YAW_RATE
    v[:, :3] = rng.uniform(-1, 1, 3) + rng.uniform(-1, 1, 3) * s  # any linear profile
    n_act = len(robot.actuated_joint_names)
    tau = rng.uniform(-5, 5, n_act) + rng.uniform(-3, 3, n_act) * s
    forces = (
        rng.uniform(-10, 10, (len(CONTACT_NAMES), 3))
        + rng.uniform(-5, 5, (len(CONTACT_NAMES), 3)) * s[:, :, None]
    )
    feet = frozenset(CONTACT_NAMES[:4])
    third = duration / 3
    schedule = ContactSchedule(
        phases=(
            ContactPhase(t0, t0 + third, feet),
            ContactPhase(
                t0 + third, t0 + 2 * third, frozenset({"FL_foot", "FR_foot", "wheel_contact"})
            ),
            ContactPhase(t0 + 2 * third, t0 + duration, feet),
        )
    )
    metadata = TrajectoryMetadata.stamp(
        name=name,
        kind="transition_down",
        robot_hash=robot.content_hash,
        column=column,
        solver=SolverReport("Solve_Succeeded", 42, 1.0 / 3.0, 1.2345678e-9, math.pi),
        notes="synthetic test trajectory",
    )
    return Trajectory(
        metadata=metadata, t=t, q=q, v=v, tau=tau, contact_forces=forces, schedule=schedule
    )


@pytest.fixture
def trajectory(robot, column) -> Trajectory:
    return synthetic_trajectory(robot, column)
