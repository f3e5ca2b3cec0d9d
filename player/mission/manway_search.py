"""``ManwaySearch``: collect the paper's 100 manway measurements while the robot stands.

Every ``period`` seconds of robot time it takes one depth image from the camera, the
camera pose from the robot's own state (the paper's :math:`R_{P|G}, \\varphi_p`), runs the
detector, and feeds the accumulator. When the accumulator has its N samples it returns
the averaged :class:`~player.perception.ManwayEstimate`, or a
:class:`~player.perception.ManwayNotFound` with the reason (the accumulator gives up after
a set number of images). The paper's body yaw sweep (+-0.3 rad over 2 s, repeated until
found) is given by :meth:`sweep`; :class:`player.behaviours.SearchManway` applies it to the
standing body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.backends.camera import DepthCamera
from player.messages import RobotState
from player.perception import (
    CameraIntrinsics,
    ManwayAccumulator,
    ManwayDetector,
    ManwayDetectorConfig,
    ManwayResult,
)


@dataclass(frozen=True, slots=True)
class ManwaySearchConfig:
    """Timing of the search."""

    period: float = 0.1  # [s] between two depth images (the camera's rate, not 1 kHz)
    sweep_amplitude: float = 0.3  # [rad] body yaw amplitude of the search motion
    sweep_duration: float = 2.0  # [s] one sweep, there and back


class ManwaySearch:
    """Collects manway measurements on tray ``tray_index``.

    Args:
        robot: the robot model (for the camera pose from the measured q).
        column: the column (expected manway size, tray radius, manway offset).
        tray_index: the tray the robot stands on.
        intrinsics: the depth camera's intrinsics.
        config: timing.
        seed: seed of the detector's random draws (RANSAC hypotheses).
    """

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        tray_index: int,
        intrinsics: CameraIntrinsics,
        config: ManwaySearchConfig = ManwaySearchConfig(),
        seed: int = 0,
    ) -> None:
        self.robot = robot
        self.config = config
        self.detector = ManwayDetector.from_column(
            intrinsics, column, tray_index, ManwayDetectorConfig(seed=seed)
        )
        self.accumulator = ManwayAccumulator.from_column(column, tray_index)
        self.images = 0
        self._next_time = -math.inf
        self._sweep_start: float | None = None

    def sweep(self, time: float) -> tuple[float, float]:
        """Body yaw offset [rad] and its rate [rad/s] of the search motion at ``time`` [s].

        A sine of ``sweep_amplitude`` and period ``sweep_duration``, from the first call.
        """
        if self._sweep_start is None:
            self._sweep_start = time
        omega = 2 * math.pi / self.config.sweep_duration
        phase = omega * (time - self._sweep_start)
        amplitude = self.config.sweep_amplitude
        return amplitude * math.sin(phase), amplitude * omega * math.cos(phase)

    def step(self, state: RobotState, camera: DepthCamera) -> ManwayResult | None:
        """Take an image if one is due; return the final result once there is one."""
        if state.time < self._next_time:
            return None
        self._next_time = state.time + self.config.period
        depth = camera.latest_image()
        pose = camera.transform_camera_to_world(state.q)
        self.images += 1
        return self.accumulator.add(self.detector.detect(depth, pose, timestamp=state.time))
