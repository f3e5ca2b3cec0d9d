"""The camera check against the manway of known size, on MuJoCo's depth images with the
sensor's noise: an honest camera passes; a mount pitched 2 deg off, mounted 2 cm off in
height, a depth scale 3 % off and a robot facing away from the manway each fail, naming
what to correct."""

import math
import re

import numpy as np
import pytest

from player.backends.depth_noise import DepthNoiseModel
from player.perception.camera_check import check_camera

N_IMAGES = 8


def rotation_about_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    transform = np.eye(4)
    transform[1:3, 1:3] = [[c, -s], [s, c]]
    return transform


@pytest.fixture(scope="module")
def standing(default_scene):
    """Noisy images from the column's start pose on tray 0 (0.8 m from the manway) and the
    camera pose the player would believe there."""
    x, y, yaw = default_scene.column.robot_start
    view = default_scene.view(x, y, yaw, tray=0)
    noise = DepthNoiseModel(default_scene.renderer.intrinsics, seed=3)
    images = [noise.apply(view.clean) for _ in range(N_IMAGES)]
    return default_scene, images, view.transform_camera_to_world


def run(standing, transform=None, images=None, **kwargs):
    scene, clean_images, believed = standing
    return check_camera(
        clean_images if images is None else images,
        believed if transform is None else transform,
        scene.renderer.intrinsics,
        scene.column,
        0,
        **kwargs,
    )


def test_an_honest_camera_passes_every_figure(standing):
    check = run(standing, known_pose=True)
    assert check.ok, check.failures
    assert check.detections == N_IMAGES
    assert abs(check.length_error) < 0.005 and abs(check.width_error) < 0.005
    assert abs(check.height_error) < 0.005
    assert check.tilt_error < math.radians(0.3)
    assert check.center_error < 0.005 and abs(check.yaw_error) < math.radians(0.5)


def test_a_mount_pitched_2_deg_off_fails_naming_camera_pitch(standing):
    _, _, believed = standing
    # the model says the camera looks 2 deg further up than it does
    check = run(standing, believed @ rotation_about_x(math.radians(2.0)))
    assert not check.ok
    assert check.tilt_error == pytest.approx(math.radians(2.0), abs=math.radians(0.3))
    # the camera looks further down than the model says: positive
    assert check.pitch_error == pytest.approx(math.radians(2.0), abs=math.radians(0.3))
    assert any("CAMERA_PITCH" in failure for failure in check.failures)
    # the size is measured in the plate's plane: the pitch does not change it
    assert abs(check.length_error) < 0.005 and abs(check.width_error) < 0.005


def test_a_mount_2_cm_off_in_height_fails_naming_the_height(standing):
    _, _, believed = standing
    raised = believed.copy()
    raised[2, 3] += 0.02
    check = run(standing, raised)
    assert not check.ok
    assert check.height_error == pytest.approx(-0.02, abs=0.004)
    assert any("mount's height" in failure for failure in check.failures)


def test_a_depth_scale_3_percent_off_fails_naming_the_depth_scale(standing):
    _, images, _ = standing
    check = run(standing, images=[1.03 * image for image in images])
    assert not check.ok
    assert check.length_error == pytest.approx(0.03 * 0.6985, abs=0.006)
    assert any("depth scale" in failure for failure in check.failures)


def test_no_manway_in_view_fails_naming_the_count(standing, default_scene):
    x, y, yaw = default_scene.column.robot_start
    away = default_scene.view(x, y, yaw + math.pi, tray=0)  # facing the rim
    check = run(standing, away.transform_camera_to_world, images=[away.clean] * N_IMAGES)
    assert not check.ok and check.detections == 0
    assert check.failures[0].startswith(f"manway found in 0 of {N_IMAGES} images")


def test_the_check_camera_command_passes_the_simulated_camera(capsys):
    from player.__main__ import main

    assert main(["check-camera", "--images", "6"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"manway found +6 of 6 images", out) and out.rstrip().endswith("PASS")
    assert main(["check-camera", "--backend", "a1"]) == 2
    assert "no depth-camera device backend" in capsys.readouterr().err
