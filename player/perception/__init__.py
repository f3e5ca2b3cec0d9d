"""Perception in the loop: the manway's four vertices from a (simulated) depth camera.

Typical use, in simulation::

    renderer = DepthRenderer(model)                      # MuJoCo camera "depth_camera"
    noise = DepthNoiseModel(renderer.intrinsics, DepthNoiseConfig(), seed=0)
    detector = ManwayDetector.from_column(renderer.intrinsics, column, tray=0)
    accumulator = ManwayAccumulator.from_column(column, tray=0)
    result = None
    while result is None:                                # e.g. during the search sweep
        depth = noise.apply(renderer.render(data))
        pose = transform_camera_to_world(robot, q)       # the player's own estimate
        result = accumulator.add(detector.detect(depth, pose, timestamp=t))
    if result.found:
        result.vertices_in_world, result.tray_center_in_world
"""

from player.perception.camera_intrinsics import CameraIntrinsics
from player.perception.camera_pose import transform_camera_to_world
from player.perception.depth_noise import MISSING, DepthNoiseConfig, DepthNoiseModel
from player.perception.depth_renderer import DepthRenderer
from player.perception.manway_accumulator import ManwayAccumulator, ManwayAccumulatorConfig
from player.perception.manway_detector import ManwayDetector, ManwayDetectorConfig
from player.perception.manway_estimate import ManwayEstimate, ManwayNotFound, ManwayResult
from player.perception.plane_fit import Plane, PlaneFitConfig, fit_plane_ransac
from player.perception.plausibility import PlausibilityConfig, check_plausibility
from player.perception.rectangle_fit import (
    Rectangle,
    fit_rectangle,
    minimum_area_rectangle,
    side_coverage,
)

__all__ = [
    "MISSING",
    "CameraIntrinsics",
    "DepthNoiseConfig",
    "DepthNoiseModel",
    "DepthRenderer",
    "ManwayAccumulator",
    "ManwayAccumulatorConfig",
    "ManwayDetector",
    "ManwayDetectorConfig",
    "ManwayEstimate",
    "ManwayNotFound",
    "ManwayResult",
    "Plane",
    "PlaneFitConfig",
    "PlausibilityConfig",
    "Rectangle",
    "check_plausibility",
    "fit_plane_ransac",
    "fit_rectangle",
    "minimum_area_rectangle",
    "side_coverage",
    "transform_camera_to_world",
]
