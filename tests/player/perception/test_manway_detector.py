"""The manway detector and the 100-sample average on rendered MuJoCo depth images.

Each test renders one or two frames; the 100 samples of an average reuse one clean
render with a fresh noise draw each (the noise model acts on top of the clean image), so
they test the averaging of sensor noise, not of changing viewpoints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from player.backends.depth_noise import DepthNoiseConfig, DepthNoiseModel
from player.exceptions import SensorError
from player.perception import (
    ManwayAccumulator,
    ManwayDetector,
    ManwayEstimate,
    ManwayNotFound,
)
from tests.player.perception.conftest import Scene, View, vertex_error

TOLERANCE = 0.02  # [m] the bound on the averaged vertices


def average(scene: Scene, view: View, tray: int, seed: int = 0):
    """Feed noisy copies of one render to an accumulator until it answers."""
    intrinsics = scene.renderer.intrinsics
    detector = ManwayDetector.from_column(intrinsics, scene.column, tray)
    model = DepthNoiseModel(intrinsics, seed=seed)
    invalid = model.invalid_mask(view.clean)
    accumulator = ManwayAccumulator.from_column(scene.column, tray)
    for k in range(accumulator.config.max_attempts):
        result = accumulator.add(
            detector.detect(
                model.apply(view.clean, invalid), view.transform_camera_to_world, 0.01 * k
            )
        )
        if result is not None:
            return result, accumulator
    raise AssertionError("the accumulator never answered")


def test_camera_pose_from_pinocchio_matches_mujoco(default_scene: Scene) -> None:
    view = default_scene.view(*default_scene.facing_manway(0, 0.8))
    np.testing.assert_allclose(
        view.transform_camera_to_world, view.transform_from_mujoco, atol=1e-9
    )


@pytest.mark.parametrize(
    ("distance", "offset", "yaw_error"),
    [(0.80, 0.0, 0.0), pytest.param(0.90, 0.05, -0.1, marks=pytest.mark.slow)],
)
def test_average_on_default_column_within_2_cm(
    default_scene: Scene, distance, offset, yaw_error
) -> None:
    pose = default_scene.facing_manway(0, distance, offset, yaw_error)
    result, accumulator = average(default_scene, default_scene.view(*pose), tray=0)
    assert isinstance(result, ManwayEstimate), result
    truth = default_scene.column.manway_vertices_in_world(0)
    assert vertex_error(result.vertices_in_world, truth) < TOLERANCE
    assert result.n_samples == 100 and accumulator.n_attempts <= 110
    manway = default_scene.column.trays[0].manway
    assert abs(result.length - manway.length) < TOLERANCE
    assert abs(result.width - manway.width) < TOLERANCE
    np.testing.assert_allclose(
        result.vertices_in_world[:, 2], default_scene.column.trays[0].height, atol=0.01
    )
    np.testing.assert_allclose(
        result.tray_center_in_world[:2], default_scene.column.center, atol=TOLERANCE
    )
    assert result.confidence > 0.5


@pytest.mark.parametrize(
    ("tray", "distance", "offset", "yaw_error"), [(0, 0.80, 0.0, 0.0), (1, 0.90, 0.05, 0.1)]
)
def test_average_on_moved_and_rotated_manways_within_2_cm(
    modified_scene: Scene, tray, distance, offset, yaw_error
) -> None:
    column = modified_scene.column
    pose = modified_scene.facing_manway(tray, distance, offset, yaw_error)
    result, _ = average(modified_scene, modified_scene.view(*pose, tray=tray), tray, seed=tray)
    assert isinstance(result, ManwayEstimate), result
    assert vertex_error(result.vertices_in_world, column.manway_vertices_in_world(tray)) < TOLERANCE
    yaw_error_mod_pi = np.remainder(result.yaw - column.trays[tray].manway.yaw + 0.5 * np.pi, np.pi)
    assert abs(yaw_error_mod_pi - 0.5 * np.pi) < 0.02
    np.testing.assert_allclose(result.tray_center_in_world[:2], column.center, atol=TOLERANCE)


def test_search_sweep_collects_the_average_across_yaws(default_scene: Scene) -> None:
    """The mission's search: body yaw swept over +-0.3 rad, a detection per image; the
    ends of the sweep lose a side of the hole and only add failures."""
    column = default_scene.column
    intrinsics = default_scene.renderer.intrinsics
    detector = ManwayDetector.from_column(intrinsics, column, 0)
    noise = DepthNoiseModel(intrinsics, seed=11)
    accumulator = ManwayAccumulator.from_column(column, 0)
    yaws = np.linspace(-0.3, 0.3, 7)
    views = [default_scene.view(*default_scene.facing_manway(0, 0.9, 0.0, float(y))) for y in yaws]
    invalid = [noise.invalid_mask(view.clean) for view in views]
    draws = 9  # 30 Hz over a 2 s sweep: about 9 images at each of the 7 yaws
    result, time = None, 0.0
    while result is None and time < 10.0:  # at most five sweeps
        sweep, step = divmod(int(round(time * 30.0)), len(yaws) * draws)
        index = step // draws if sweep % 2 == 0 else len(yaws) - 1 - step // draws
        image = noise.apply(views[index].clean, invalid[index])
        result = accumulator.add(
            detector.detect(image, views[index].transform_camera_to_world, time)
        )
        time += 1.0 / 30.0
    assert isinstance(result, ManwayEstimate), result
    assert accumulator.failures  # the ends of the sweep did not see the whole hole
    assert result.timestamp < 6.0  # found within three sweeps
    assert vertex_error(result.vertices_in_world, column.manway_vertices_in_world(0)) < TOLERANCE


def test_single_clean_detection_is_accurate_and_ordered(default_scene: Scene) -> None:
    view = default_scene.view(*default_scene.facing_manway(0, 0.85))
    detector = ManwayDetector.from_column(
        default_scene.renderer.intrinsics, default_scene.column, 0
    )
    result = detector.detect(view.clean, view.transform_camera_to_world, timestamp=1.5)
    assert isinstance(result, ManwayEstimate), result
    assert result.n_samples == 1 and result.timestamp == 1.5
    truth = default_scene.column.manway_vertices_in_world(0)
    assert vertex_error(result.vertices_in_world, truth) < TOLERANCE
    # Counter-clockwise seen from above: positive shoelace area.
    x, y = result.vertices_in_world[:, 0], result.vertices_in_world[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0.0
    assert -0.5 * np.pi < result.yaw <= 0.5 * np.pi


def test_manway_out_of_view_is_not_found(default_scene: Scene) -> None:
    x, y, yaw = default_scene.facing_manway(0, 0.8)
    view = default_scene.view(x, y, yaw + np.pi)  # looking at the wall, away from the hole
    result, accumulator = average(default_scene, view, tray=0)
    assert isinstance(result, ManwayNotFound)
    assert "too few detections" in result.reason and accumulator.n_detections == 0


@pytest.mark.parametrize("yaw_error", [0.3, -0.3])
def test_manway_half_out_of_view_is_never_a_wrong_rectangle(
    default_scene: Scene, yaw_error
) -> None:
    """At the ends of the search sweep one side leaves the image."""
    view = default_scene.view(*default_scene.facing_manway(0, 0.8, 0.0, yaw_error))
    detector = ManwayDetector.from_column(
        default_scene.renderer.intrinsics, default_scene.column, 0
    )
    noise = DepthNoiseModel(default_scene.renderer.intrinsics, seed=5)
    truth = default_scene.column.manway_vertices_in_world(0)
    for _ in range(10):
        result = detector.detect(noise.apply(view.clean), view.transform_camera_to_world)
        if result.found:
            assert vertex_error(result.vertices_in_world, truth) < TOLERANCE
        else:
            assert "out of view" in result.reason or "samples" in result.reason


def test_manway_is_found_from_the_robot_start_pose(default_scene: Scene) -> None:
    """The mission's first search happens at ``column.robot_start`` (0.80 m from the
    manway's centre, facing it): every detection there finds the manway, within 2 cm."""
    x, y, yaw = default_scene.column.robot_start
    view = default_scene.view(x, y, yaw)
    detector = ManwayDetector.from_column(
        default_scene.renderer.intrinsics, default_scene.column, 0
    )
    noise = DepthNoiseModel(default_scene.renderer.intrinsics, seed=2)
    truth = default_scene.column.manway_vertices_in_world(0)
    for _ in range(5):
        result = detector.detect(noise.apply(view.clean), view.transform_camera_to_world)
        assert result.found, result
        assert vertex_error(result.vertices_in_world, truth) < TOLERANCE


def test_heavy_dropout_lowers_confidence_and_never_misleads(default_scene: Scene) -> None:
    """With 60 % of the pixels dropped, 0.8 m from the manway facing it, the detector still
    finds it in (nearly) every image, with a lower confidence, never a wrong rectangle.

    Measured: 10 of 10 found, confidence 0.33-0.36 of the clean one; one miss is allowed.
    """
    view = default_scene.view(*default_scene.facing_manway(0, 0.8))
    intrinsics = default_scene.renderer.intrinsics
    detector = ManwayDetector.from_column(intrinsics, default_scene.column, 0)
    truth = default_scene.column.manway_vertices_in_world(0)
    clean_result = detector.detect(
        DepthNoiseModel(intrinsics, seed=1).apply(view.clean), view.transform_camera_to_world
    )
    assert isinstance(clean_result, ManwayEstimate)
    noise = DepthNoiseModel(intrinsics, DepthNoiseConfig(dropout=0.6), seed=1)
    invalid = noise.invalid_mask(view.clean)
    found = 0
    for _ in range(10):
        result = detector.detect(noise.apply(view.clean, invalid), view.transform_camera_to_world)
        if result.found:
            found += 1
            assert result.confidence < 0.8 * clean_result.confidence
            assert vertex_error(result.vertices_in_world, truth) < TOLERANCE
    assert found >= 9, f"found in {found} of 10 images"


def test_wrong_expected_size_is_rejected_as_implausible(default_scene: Scene) -> None:
    view = default_scene.view(*default_scene.facing_manway(0, 0.8))
    column = default_scene.column
    manway = column.trays[0].manway
    smaller = dataclasses.replace(manway, length=manway.length - 0.08)
    detector = ManwayDetector(
        default_scene.renderer.intrinsics,
        smaller,
        column.tray_radius,
        column.plate_thickness,
        column.trays[0].height,
    )
    result = detector.detect(view.clean, view.transform_camera_to_world)
    assert isinstance(result, ManwayNotFound) and "implausible size" in result.reason


def test_corrupt_images_raise_or_are_not_found(default_scene: Scene) -> None:
    view = default_scene.view(*default_scene.facing_manway(0, 0.8))
    detector = ManwayDetector.from_column(
        default_scene.renderer.intrinsics, default_scene.column, 0
    )
    pose = view.transform_camera_to_world
    with pytest.raises(SensorError, match="empty"):
        detector.detect(np.zeros((0, 0)), pose)
    with pytest.raises(SensorError, match="shape"):
        detector.detect(view.clean[:-1], pose)
    with pytest.raises(SensorError, match="dtype"):
        detector.detect(view.clean.astype(np.int32), pose)
    for bad in (np.inf, -np.inf, -1.0):
        image = view.clean.copy()
        image[100, 37] = bad
        with pytest.raises(SensorError, match=r"\(100, 37\)"):
            detector.detect(image, pose)
    with pytest.raises(SensorError, match="pose"):
        detector.detect(view.clean, pose[:3])
    with pytest.raises(SensorError, match="rotation"):
        detector.detect(view.clean, np.diag([1.0, 1.0, 2.0, 1.0]))
    all_nan = np.full_like(view.clean, np.nan)
    assert isinstance(detector.detect(all_nan, pose), ManwayNotFound)
    assert isinstance(detector.detect(np.zeros_like(view.clean), pose), ManwayNotFound)
    # NaN holes are missing pixels, not errors: a sprinkle of them still finds the manway.
    sprinkled = view.clean.copy()
    sprinkled[::7, ::5] = np.nan
    assert detector.detect(sprinkled, pose).found


def test_results_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        ManwayNotFound("x").reason = "y"  # type: ignore[misc]


@pytest.mark.slow
def test_pose_grid_never_gives_a_wrong_rectangle(
    default_scene: Scene, modified_scene: Scene
) -> None:
    """Across distances, lateral offsets and yaw errors, a single noisy detection is either
    within tolerance of the truth or a ``ManwayNotFound``; most poses 0.8 m or more away
    face it squarely find it."""
    missed = []
    for scene, tray in ((default_scene, 0), (modified_scene, 0), (modified_scene, 1)):
        intrinsics = scene.renderer.intrinsics
        detector = ManwayDetector.from_column(intrinsics, scene.column, tray)
        noise = DepthNoiseModel(intrinsics, seed=tray)
        truth = scene.column.manway_vertices_in_world(tray)
        for distance in (0.6, 0.8, 0.9, 1.0):  # farther puts the base off the plate
            for offset in (-0.1, 0.1):
                for yaw_error in (-0.25, 0.0, 0.25):
                    pose = scene.facing_manway(tray, distance, offset, yaw_error)
                    view = scene.view(*pose, tray=tray)
                    result = detector.detect(
                        noise.apply(view.clean), view.transform_camera_to_world
                    )
                    if not result.found and distance >= 0.8 and yaw_error == 0.0:
                        missed.append((scene.column.source, tray, pose, result.reason))
                    if result.found:
                        error = vertex_error(result.vertices_in_world, truth)
                        assert error < TOLERANCE, (scene.column.source, tray, pose, error)
    assert not missed
