"""Perception in the loop: the manway's four vertices from a (simulated) depth camera.

Perception takes a depth image and the camera's intrinsics, never a simulator (images
come from a backend's :class:`player.backends.DepthCamera`; the MuJoCo one renders them
and adds Kinect-like noise in ``player.backends``). Typical use::

    camera = backend.depth_camera
    detector = ManwayDetector.from_column(camera.intrinsics, column, tray=0)
    accumulator = ManwayAccumulator.from_column(column, tray=0)
    result = None
    while result is None:                                # e.g. during the search sweep
        depth = camera.latest_image()
        pose = transform_camera_to_world(robot, q)       # the player's own estimate
        result = accumulator.add(detector.detect(depth, pose, timestamp=t))
    if result.found:
        result.vertices_in_world, result.tray_center_in_world

Where it works (default camera mount: 0.16 m ahead of and 0.075 m above the trunk centre,
pitched 0.55 rad down; NFOV-like 320x288, fovy 65 deg, 0.5 m minimum range): with the
base 0.8..1.0 m from the manway's centre, facing it within about +-0.2 rad (the default
column's ``robot_start`` is 0.80 m away). Closer, the hole's near edge falls inside the
0.5 m minimum range or behind the front thighs and the detector says ``ManwayNotFound``.
At +-0.3 rad a long side leaves the image.

Cost: about 35 ms per detection and 16 ms per render on one core, so the 100-sample
average takes about 4 s; run it at the camera's rate beside the control loop, never in
the 1 kHz tick.
"""

from player.perception.camera_intrinsics import CameraIntrinsics
from player.perception.camera_pose import transform_camera_to_world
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
    "CameraIntrinsics",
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
