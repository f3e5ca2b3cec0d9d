"""Pinhole intrinsics, and that MuJoCo's depth images follow them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.mujoco_scene import CAMERA_FOVY, CAMERA_HEIGHT, CAMERA_WIDTH
from player.backends.depth_renderer import DepthRenderer
from player.exceptions import SensorError
from player.perception import CameraIntrinsics
from tests.player.perception.conftest import Scene


def test_from_fovy_matches_the_field_of_view() -> None:
    camera = CameraIntrinsics.from_fovy(320, 288, math.radians(65.0))
    rays = camera.ray_directions()
    # The centres of the top and bottom pixel rows lie half a pixel inside the frustum.
    top_edge = -rays[0, 0, 1] + 0.5 / camera.fy  # tangent of the half field of view
    assert math.isclose(2 * math.atan(top_edge), math.radians(65.0), rel_tol=1e-9)
    assert camera.fx == camera.fy and camera.cx == 159.5 and camera.cy == 143.5
    assert camera.shape == (288, 320)


def test_project_inverts_deproject() -> None:
    camera = CameraIntrinsics.from_fovy(40, 30, 1.0)
    depth = np.random.default_rng(0).uniform(0.5, 5.0, camera.shape)
    points = camera.deproject(depth)
    np.testing.assert_allclose(points[..., 2], depth)
    pixels = camera.project(points)
    np.testing.assert_allclose(pixels[..., 0], np.arange(40)[None, :].repeat(30, 0), atol=1e-9)
    np.testing.assert_allclose(pixels[..., 1], np.arange(30)[:, None].repeat(40, 1), atol=1e-9)


def test_rendered_plate_lies_at_the_tray_height(default_scene: Scene) -> None:
    """Depth is along the optical axis, row 0 is the top and the pose is the optical frame:
    the plate's pixels, back-projected and mapped to the world, lie on the plate."""
    view = default_scene.view(*default_scene.facing_manway(0, 0.8))
    camera = default_scene.renderer.intrinsics
    assert camera.shape == view.clean.shape == (288, 320)
    points = camera.deproject(view.clean).reshape(-1, 3)
    transform = view.transform_camera_to_world
    world = points @ transform[:3, :3].T + transform[:3, 3]
    height = default_scene.column.trays[0].height
    on_plate = np.abs(world[:, 2] - height) < 0.003
    assert on_plate.sum() > 10_000
    # Those points are on the plate itself: outside the hole, inside the rim.
    sample = world[on_plate][::50, :2]
    column = default_scene.column
    assert all(column.is_on_plate(0, xy, margin=-0.02) for xy in sample)
    # The bottom rows look down, near the robot, the top rows far away.
    assert np.median(view.clean[-40:, 140:180]) < np.median(view.clean[:40, 140:180])


def test_renderer_names_a_missing_camera(default_scene: Scene) -> None:
    with pytest.raises(SensorError, match="no camera named 'kinect'"):
        DepthRenderer(default_scene.model, camera="kinect")


def test_renderer_intrinsics_come_from_the_model(default_scene: Scene) -> None:
    camera = default_scene.renderer.intrinsics
    expected = CameraIntrinsics.from_fovy(CAMERA_WIDTH, CAMERA_HEIGHT, math.radians(CAMERA_FOVY))
    assert camera == expected
