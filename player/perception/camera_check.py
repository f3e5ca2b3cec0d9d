"""The depth camera's calibration check against the manway of known size.

The camera's extrinsics (its mount on the trunk, ``models.robot_description``:
``CAMERA_PITCH`` and the mount's offset) and its depth scale are what the manway's
measurement rests on. With the robot standing still on a tray, facing the manway, this
compares what the camera measures in a handful of depth images with what the column file
and the robot's own kinematics say it should measure:

- **size**: the hole's long and short sides (median over the images) against the column
  file's. Only the depth scale and the intrinsics change them: the rectangle is fitted in
  the plate's plane, whatever the camera's pose;
- **plate plane**: the plate's plane fitted in the optical frame against the one the
  believed camera pose predicts (its normal is world up seen from the camera, its offset
  the camera's height above the plate). A wrong mount pitch or roll tilts it (reported
  signed about the optical x axis, the mount's pitch, and in all); a wrong mount height or
  depth offset moves it;
- **placement**, only when the robot stands at a known pose (in a simulation, or on a
  marked spot): the hole's centre and heading in the world against the column file's. A
  wrong mount yaw or lateral offset moves them; without a known pose they are
  indistinguishable from an error of the base's pose, which is what the manway fix
  measures.

Pure: images and the believed camera pose in, a verdict out. The capture is the caller's
(``python -m player check-camera`` in simulation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from models.column import ColumnGeometry
from player.perception.camera_intrinsics import CameraIntrinsics
from player.perception.manway_detector import ManwayDetector
from player.perception.manway_estimate import ManwayEstimate


@dataclass(frozen=True, slots=True)
class CameraCheckConfig:
    """Tolerances of the check.

    Attributes:
        min_detections: images in which the manway must be found.
        max_size_error: [m] on each side of the hole.
        max_height_error: [m] on the camera's height above the plate.
        max_tilt_error: [rad] between the measured and predicted plate normals.
        max_center_error: [m] on the hole's centre in the world (known pose only).
        max_yaw_error: [rad] on the hole's heading in the world (known pose only).
    """

    min_detections: int = 5
    max_size_error: float = 0.01
    max_height_error: float = 0.01
    max_tilt_error: float = math.radians(1.0)
    max_center_error: float = 0.01
    max_yaw_error: float = math.radians(1.0)


@dataclass(frozen=True, slots=True)
class CameraCheck:
    """The check's figures and verdict.

    Attributes:
        ok: every figure within its tolerance.
        detections: images in which the manway was found, of ``images``.
        images: images taken.
        length_error, width_error: [m] measured minus known sides.
        height_error: [m] measured minus predicted camera height above the plate.
        tilt_error: [rad] angle between the measured and the predicted plate normal.
        pitch_error: [rad] its part about the optical x axis (the mount's pitch), signed:
            positive when the camera looks further down than the model says.
        center_error: [m] horizontal distance of the measured hole centre from the column
            file's (NaN without a known pose).
        yaw_error: [rad] measured minus the column file's heading, wrapped (NaN without).
        failures: one line per figure out of tolerance, naming what to correct.
    """

    ok: bool
    detections: int
    images: int
    length_error: float
    width_error: float
    height_error: float
    tilt_error: float
    pitch_error: float
    center_error: float
    yaw_error: float
    failures: tuple[str, ...]

    def rows(self) -> list[tuple[str, str, str]]:
        """(figure, value, tolerance-free unit text) rows for a printed table."""
        return [
            ("manway found", f"{self.detections} of {self.images} images", ""),
            ("long side error", f"{self.length_error * 1e3:+.1f}", "mm"),
            ("short side error", f"{self.width_error * 1e3:+.1f}", "mm"),
            ("height above plate error", f"{self.height_error * 1e3:+.1f}", "mm"),
            ("plate tilt error", f"{math.degrees(self.tilt_error):.2f}", "deg"),
            ("  of which mount pitch", f"{math.degrees(self.pitch_error):+.2f}", "deg"),
            ("hole centre error", f"{self.center_error * 1e3:.1f}", "mm"),
            ("hole heading error", f"{math.degrees(self.yaw_error):+.2f}", "deg"),
        ]


def check_camera(
    images: Sequence[np.ndarray],
    transform_camera_to_world: np.ndarray,
    intrinsics: CameraIntrinsics,
    column: ColumnGeometry,
    tray: int,
    known_pose: bool = False,
    config: CameraCheckConfig = CameraCheckConfig(),
) -> CameraCheck:
    """Judge the camera from depth images taken standing still.

    Args:
        images: depth images (height, width) [m] taken from one pose.
        transform_camera_to_world: (4, 4) the optical frame's pose the player believes
            (from the robot model's extrinsics and the robot's configuration).
        intrinsics: the camera's intrinsics.
        column: the column (the manway's known size and placement).
        tray: the tray the robot stands on, facing its manway.
        known_pose: the robot's base pose is known (the placement is checked too).
        config: tolerances.

    Raises:
        SensorError: an image or the pose is malformed (from the detector).
    """
    detector = ManwayDetector.from_column(intrinsics, column, tray)
    sides, normals, heights, centers, yaws = [], [], [], [], []
    last_reason = ""
    for image in images:
        result = detector.detect(image, transform_camera_to_world)
        if not isinstance(result, ManwayEstimate):
            last_reason = result.reason
            continue
        plane = detector.last_plane
        assert plane is not None  # a found manway had a plate
        sides.append((result.length, result.width))
        normals.append(plane.normal)
        heights.append(plane.offset)
        centers.append(result.center_in_world[:2])
        yaws.append(result.yaw)
    n = len(sides)
    nan = math.nan
    if n < config.min_detections:
        return CameraCheck(
            False, n, len(images), nan, nan, nan, nan, nan, nan, nan,
            (f"manway found in {n} of {len(images)} images (at least {config.min_detections})"
             f"{': ' + last_reason if last_reason else ''}; face the manway from 0.6-1 m",),
        )  # fmt: skip
    manway = column.trays[tray].manway
    length, width = np.median(np.array(sides), axis=0)
    rotation, position = transform_camera_to_world[:3, :3], transform_camera_to_world[:3, 3]
    predicted_up = rotation[2]  # world z in the optical frame
    predicted_height = float(position[2] - column.trays[tray].height)
    normal = np.median(np.array(normals), axis=0)
    normal /= np.linalg.norm(normal)
    tilt = math.acos(min(1.0, float(normal @ predicted_up)))
    # about the optical x axis: the normal's angle in the optical y-z plane
    pitch = math.atan2(normal[1], normal[2]) - math.atan2(predicted_up[1], predicted_up[2])
    pitch = -math.remainder(pitch, 2.0 * math.pi)
    height_error = float(np.median(heights)) - predicted_height
    center_error = yaw_error = nan
    if known_pose:
        center = np.median(np.array(centers), axis=0)
        center_error = float(np.hypot(*(center - column.manway_center_in_world(tray)[:2])))
        # about the column file's heading, each wrapped first: a hole near +-90 deg has
        # measured headings on both ends of (-90, 90] deg
        yaw_error = float(np.median([math.remainder(y - manway.yaw, math.pi) for y in yaws]))
    failures = []
    if abs(length - manway.length) > config.max_size_error or (
        abs(width - manway.width) > config.max_size_error
    ):
        failures.append(
            f"the hole measures {length:.3f} x {width:.3f} m, not {manway.length:.3f} x "
            f"{manway.width:.3f} m (tolerance {config.max_size_error * 1e3:.0f} mm): check "
            "the camera's depth scale and intrinsics"
        )
    if abs(height_error) > config.max_height_error:
        failures.append(
            f"the plate is {height_error * 1e3:+.1f} mm from where the kinematics put it "
            f"below the camera (tolerance {config.max_height_error * 1e3:.0f} mm): check the "
            "camera mount's height in models/robot_description.py and the depth offset"
        )
    if tilt > config.max_tilt_error:
        failures.append(
            f"the plate is tilted {math.degrees(tilt):.2f} deg from where the kinematics put "
            f"it ({math.degrees(pitch):+.2f} deg about the camera's x axis; tolerance "
            f"{math.degrees(config.max_tilt_error):.1f} deg): correct CAMERA_PITCH (and the "
            "mount's roll) in models/robot_description.py"
        )
    if known_pose and center_error > config.max_center_error:
        failures.append(
            f"the hole's centre is {center_error * 1e3:.1f} mm from the column file's "
            f"(tolerance {config.max_center_error * 1e3:.0f} mm): check the mount's offset "
            "and the robot's placement"
        )
    if known_pose and abs(yaw_error) > config.max_yaw_error:
        failures.append(
            f"the hole's heading is {math.degrees(yaw_error):+.2f} deg off the column "
            f"file's (tolerance {math.degrees(config.max_yaw_error):.1f} deg): check the "
            "mount's yaw and the robot's placement"
        )
    return CameraCheck(
        not failures,
        n,
        len(images),
        float(length - manway.length),
        float(width - manway.width),
        height_error,
        tilt,
        pitch,
        center_error,
        yaw_error,
        tuple(failures),
    )
