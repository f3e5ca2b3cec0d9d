"""Animate a library trajectory in Meshcat, in real time, with its contact forces as arrows.

Visualisation only: nothing in the optimiser imports this module.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

import library
from models import ColumnGeometry, RobotModel
from models.meshcat_view import ColumnViewer
from models.robot_description import FOOT_FRAMES, FOOT_RADIUS, WHEEL_RADIUS

FORCE_SCALE = 0.004  # [m/N] arrow length per newton
FRAME_PERIOD = 1.0 / 30.0  # [s] display period


def contact_points_in_world(robot: RobotModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Contact points (5, 3) [m] of the feet and the wheel at ``q`` (library contact order)."""
    pin.framesForwardKinematics(robot.model, data, q)
    down = np.array([0.0, 0.0, 1.0])
    points = [data.oMf[robot.frame_id(f)].translation - FOOT_RADIUS * down for f in FOOT_FRAMES]
    points.append(data.oMf[robot.frame_id("arm_wheel")].translation - WHEEL_RADIUS * down)
    return np.array(points)


def play(
    name: str | list[str],
    column: ColumnGeometry,
    tray: int = 0,
    loops: int = 1,
    directory: str | None = None,
) -> None:
    """Load ``name`` (or each of a list, played one after the other: a pre-motion, its
    transition and its post-motion), place it at tray ``tray``'s manway and animate it
    ``loops`` times."""
    robot = RobotModel()
    kwargs = {} if directory is None else {"directory": directory}
    names = [name] if isinstance(name, str) else list(name)
    trajectories = [
        library.trajectory_in_world(
            library.load(n, robot_hash=robot.content_hash, column=column, **kwargs), column, tray
        )
        for n in names
    ]
    viewer = ColumnViewer(column, robot)
    viewer.frame_robot(trajectories[0].q[0])
    total = sum(t.duration for t in trajectories)
    print(f"Meshcat: open {viewer.url} ({', '.join(names)}, {total:.2f} s)", flush=True)
    data = robot.model.createData()
    for _ in range(loops):
        for trajectory in trajectories:
            _animate(robot, viewer, data, trajectory)


def _animate(
    robot: RobotModel, viewer: ColumnViewer, data: pin.Data, trajectory: library.Trajectory
) -> None:
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) <= trajectory.duration:
        t = trajectory.start_time + elapsed
        j = int(np.clip(np.searchsorted(trajectory.t, t) - 1, 0, trajectory.n_knots - 2))
        alpha = (t - trajectory.t[j]) / (trajectory.t[j + 1] - trajectory.t[j])
        q = pin.interpolate(robot.model, trajectory.q[j], trajectory.q[j + 1], alpha)
        viewer.display(q)
        points = contact_points_in_world(robot, data, q)
        f = trajectory.contact_forces
        forces = (1 - alpha) * f[j] + alpha * f[j + 1]
        for c, contact in enumerate(library.CONTACT_NAMES):
            viewer.draw_arrow(contact, points[c], forces[c], scale=FORCE_SCALE)
        time.sleep(FRAME_PERIOD)
