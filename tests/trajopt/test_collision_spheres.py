"""The collision balls cover the robot's MuJoCo collision primitives to within a few mm.

The optimiser keeps every ball ``collision_margin`` clear of the plates; a point of a
primitive that lies ``d`` outside every ball is then only ``margin - d`` clear. The test
samples the surfaces of the trunk box, hip and shoulder cylinders, thigh and calf boxes
of the scene MuJoCo plays and checks ``d`` against :data:`UNCOVERED_MAX`.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from models import RobotModel, default_column
from models.mujoco_scene import build_scene
from trajopt.collision_spheres import COLLISION_SPHERES
from trajopt.collocation_config import CollocationConfig

UNCOVERED_MAX = 0.01  # [m] at most this much of a primitive outside every ball
BODIES = (
    "trunk",
    "FL_hip",
    "FL_thigh",
    "FL_calf",
    "RR_hip",
    "RR_thigh",
    "RR_calf",
    "arm_turret",
    "arm_boom",
    "arm_slider",
    "arm_fork",
)


def _surface_points_in_geom(kind: int, size: np.ndarray, n: int, rng) -> np.ndarray:
    """(n, 3) [m] random points on a box's or cylinder's surface, in the geom frame."""
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        points = rng.uniform(-1.0, 1.0, (n, 3)) * size
        axis = rng.integers(0, 3, n)
        rows = np.arange(n)
        points[rows, axis] = np.sign(points[rows, axis]) * size[axis]
        return points
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        angle = rng.uniform(0.0, 2 * np.pi, n)
        radius = np.where(rng.uniform(size=n) < 0.5, size[0], size[0] * rng.uniform(size=n))
        z = np.where(radius < size[0], rng.choice([-1.0, 1.0], n), rng.uniform(-1, 1, n))
        return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), z * size[1]])
    raise AssertionError(f"unexpected geom type {kind}")


def _balls_in_body(robot: RobotModel, body: str) -> list[tuple[np.ndarray, float]]:
    """(centre in the body's joint frame [m], radius [m]) of the balls fixed in it.

    A ball centred on a child joint's axis origin stays put as that joint turns, so it
    counts too (the first thigh ball covers the hip body's shoulder cylinder).
    """
    model = robot.model
    joint = model.frames[robot.frame_id(body)].parentJoint
    balls = []
    for sphere in COLLISION_SPHERES:
        frame = model.frames[robot.frame_id(sphere.frame)]
        centre = frame.placement.act(np.array(sphere.offset))
        if frame.parentJoint == joint:
            balls.append((centre, sphere.radius))
        elif model.parents[frame.parentJoint] == joint and np.linalg.norm(centre) < 1e-9:
            balls.append((model.jointPlacements[frame.parentJoint].translation, sphere.radius))
    return balls


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return build_scene(default_column())


@pytest.mark.parametrize("body", BODIES)
def test_balls_cover_the_body(robot: RobotModel, model: mujoco.MjModel, body: str) -> None:
    balls = _balls_in_body(robot, body)
    assert balls, f"no collision ball on {body}"
    rng = np.random.default_rng(0)
    body_id = model.body(body).id
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body_id]
    checked = 0
    for g in geoms:
        kind = int(model.geom_type[g])
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            continue  # the foot ball is itself a collision ball
        local = _surface_points_in_geom(kind, model.geom_size[g], 4000, rng)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, model.geom_quat[g])
        points = local @ rotation.reshape(3, 3).T + model.geom_pos[g]
        outside = np.min(
            [np.linalg.norm(points - centre, axis=1) - radius for centre, radius in balls], axis=0
        )
        assert outside.max() <= UNCOVERED_MAX, (
            f"{model.geom(g).name}: a point {outside.max() * 1e3:.1f} mm outside every ball "
            f"at {points[np.argmax(outside)]}"
        )
        checked += 1
    assert checked > 0


def test_uncovered_part_is_inside_the_margin() -> None:
    assert CollocationConfig().collision_margin > UNCOVERED_MAX
