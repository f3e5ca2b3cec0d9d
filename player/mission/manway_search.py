"""``ManwaySearch``: collect the paper's 100 manway measurements while the robot stands.

Every ``period`` seconds of robot time it takes one frame from the camera and the camera
pose from the robot's own state (the paper's :math:`R_{P|G}, \\varphi_p`), and hands both to
a :class:`~player.mission.detection_pipeline.DetectionPipeline`; the frame's detection
is collected at the next period (one period behind, so that the detector can run beside
the control loop) and fed to the accumulator. When the accumulator has its N samples it returns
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
from player.mission.detection_pipeline import DetectionPipeline, InlineDetection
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
        pipeline: where the detector runs (default: inline, in this process); the search
            configures it for this tray on its first frame.
    """

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        tray_index: int,
        intrinsics: CameraIntrinsics,
        config: ManwaySearchConfig = ManwaySearchConfig(),
        seed: int = 0,
        pipeline: DetectionPipeline | None = None,
    ) -> None:
        self.robot = robot
        self.pipeline = pipeline or InlineDetection()
        self.config = config
        self.detector = ManwayDetector.from_column(
            intrinsics, column, tray_index, ManwayDetectorConfig(seed=seed)
        )
        self.accumulator = ManwayAccumulator.from_column(column, tray_index)
        self.images = 0
        self._pending = False  # a frame's detection is to be collected
        self._configured = False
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
        """If a frame is due: collect the last frame's detection, then take the next frame;
        return the final result once there is one (then no further frame is taken).

        Raises:
            SensorError: the camera or a frame failed.
            BackendError: the detection pipeline failed.
        """
        if state.time < self._next_time:
            return None
        self._next_time = state.time + self.config.period
        if self._pending:
            self._pending = False
            result = self.accumulator.add(self.pipeline.collect())
            if result is not None:
                return result
        if not self._configured:
            self.pipeline.configure(self.detector, camera.image_model())
            self._configured = True
        raw = camera.capture()
        self.pipeline.submit(raw, camera.transform_camera_to_world(state.q), state.time)
        self._pending = True
        self.images += 1
        return None
