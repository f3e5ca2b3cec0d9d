"""Collision screening keeps exactly the clearances within its distance, in metres."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from trajopt.collision_screening import check_points, gaps, screen, worst_violation
from trajopt.collision_spheres import COLLISION_SPHERES, sphere_index
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import PLATE_SOLIDS, ManwayScene
from trajopt.transitions import ready_configuration

MARGIN, WALL = 0.025, 0.5  # [m]


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def knots(robot: RobotModel) -> KnotFunctions:
    return KnotFunctions(robot)


def test_gaps_are_distances_minus_radius_and_margin(robot: RobotModel, knots: KnotFunctions):
    scene = ManwayScene()
    q = ready_configuration(robot, scene)
    g = gaps(knots, "fine", q, scene.as_vector(), MARGIN, WALL)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    lower = PLATE_SOLIDS.index("lower")
    for sphere in COLLISION_SPHERES:
        centre = data.oMf[robot.frame_id(sphere.frame)].act(np.array(sphere.offset))
        expected = centre[2] + scene.spacing - sphere.radius - MARGIN
        assert g[sphere_index(sphere.name), lower] == pytest.approx(expected, abs=1e-12)
    # the trunk's balls sit above the near part of the upper plate: gap = height - r - m
    near = PLATE_SOLIDS.index("near")
    ball = COLLISION_SPHERES[sphere_index("trunk_000")]
    centre = data.oMf[robot.frame_id("trunk")].act(np.array(ball.offset))
    assert centre[0] < -scene.hole_width / 2 and abs(centre[1]) < scene.hole_length / 2
    assert g[sphere_index("trunk_000"), near] == pytest.approx(
        centre[2] - ball.radius - MARGIN, abs=1e-9
    )


def test_screen_keeps_the_near_entries_and_the_check_flags_the_rest(
    robot: RobotModel, knots: KnotFunctions
) -> None:
    scene = ManwayScene()
    q0 = ready_configuration(robot, scene)
    motion = np.stack([q0, q0, q0])
    kept = screen(knots, "fine", motion, scene.as_vector(), MARGIN, WALL, 1, 0.1)
    assert set(kept) == set(check_points(3, 1, static=False))
    g = gaps(knots, "fine", q0, scene.as_vector(), MARGIN, WALL).ravel(order="F")
    assert kept[(0, 0)] == set(np.nonzero(g < 0.1)[0].tolist())
    assert 0 < len(kept[(0, 0)]) < g.size
    everything = {check: list(range(g.size)) for check in kept}
    assert worst_violation(
        knots, "fine", motion, scene.as_vector(), MARGIN, WALL, 1, everything
    ) == pytest.approx(max(0.0, -g.min()))
    far = {check: [int(np.argmax(g))] for check in kept}
    assert worst_violation(knots, "fine", motion, scene.as_vector(), MARGIN, WALL, 1, far) == 0.0
