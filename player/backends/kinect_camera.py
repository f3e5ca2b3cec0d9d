"""``KinectDepthCamera``: the robot's depth camera, an Azure Kinect DK, through ``pyk4a``.

The paper's perception uses "a Kinect package". The Azure Kinect DK is read here through
``pyk4a`` (github.com/etiennedub/pyk4a, on PyPI), the maintained Python binding of
Microsoft's Azure Kinect Sensor SDK. The SDK itself is a system library, installed apart
from pip. Microsoft stopped making the device in 2023. Orbbec's Femto Bolt is its
successor and is read through the same SDK calls, with Orbbec's K4A wrapper in place of
Microsoft's library. ``pyk4a`` is not a dependency of the project; it is imported when a
camera is opened.

The depth stream: ``NFOV_UNBINNED`` (640 x 576, 0.5-3.86 m, the mode for a hole 0.6-1 m
away), 30 fps, colour off. ``capture.depth`` is uint16 millimetres along the optical axis,
0 where there is no reading. The depth camera's lens is far from a pinhole: its
calibration gives OpenCV's rational Brown-Conrady model, ``k1..k6, p1, p2``. Perception
assumes a pinhole (:class:`~player.perception.camera_intrinsics.CameraIntrinsics`), so
each frame is resampled onto a virtual pinhole camera with the same ``fx, fy, cx, cy``
(:class:`Undistortion`). Nearest neighbour is used, because interpolating depth across an
edge would invent points between the plate and the tray below.

The extrinsics are the robot description's camera frame (``models.robot_description``),
checked by ``python -m player check-camera`` (:mod:`player.perception.camera_check`).

Not tested against a device here: the tests drive this class through a stand-in for
``pyk4a`` with the same calls. The resampling is tested against a distortion applied to a
synthetic image.
"""

from __future__ import annotations

import contextlib
import importlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.robot_model import RobotModel
from player.backends.camera import DepthCamera
from player.exceptions import BackendError, SensorError
from player.perception.camera_intrinsics import CameraIntrinsics

MILLIMETRE = 1e-3  # [m] per count of capture.depth
_MAX_QUEUED = 8  # captures read past at most, to reach the newest


@dataclass(frozen=True, slots=True)
class KinectConfig:
    """How the camera is opened.

    Attributes:
        device_id: which connected device (0: the first).
        timeout: [s] how long one capture may take before it is a sensor fault.
        max_depth: [m] readings beyond this are dropped (the mode's range, 3.86 m).
    """

    device_id: int = 0
    timeout: float = 0.2
    max_depth: float = 3.86

    def __post_init__(self) -> None:
        for name in ("timeout", "max_depth"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"KinectConfig.{name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True, slots=True)
class BrownConrady:
    """OpenCV's rational lens distortion, the Azure Kinect calibration's model.

    Attributes:
        k: (6,) radial k1..k6.
        p: (2,) tangential p1, p2.
    """

    k: tuple[float, float, float, float, float, float]
    p: tuple[float, float]

    @classmethod
    def from_opencv(cls, coefficients: np.ndarray) -> BrownConrady:
        """From OpenCV's order ``k1, k2, p1, p2, k3, k4, k5, k6`` (``pyk4a``'s
        ``get_distortion_coefficients``)."""
        c = [float(x) for x in np.asarray(coefficients, dtype=float).ravel()]
        if len(c) != 8:
            raise ValueError(f"expected 8 distortion coefficients, got {len(c)}")
        return cls((c[0], c[1], c[4], c[5], c[6], c[7]), (c[2], c[3]))

    def distort(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised pinhole coordinates (x, y) -> where the lens images them."""
        k1, k2, k3, k4, k5, k6 = self.k
        p1, p2 = self.p
        r2 = x * x + y * y
        radial = (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return xd, yd


class Undistortion:
    """Resamples a distorted depth image onto the pinhole camera ``intrinsics``.

    For each pixel of the pinhole image, the lens model gives where the real camera sees
    that ray; the nearest real pixel is taken, and a pixel outside the real image gets no
    reading (0).

    Args:
        intrinsics: the pinhole camera (and the real camera's fx, fy, cx, cy).
        lens: the real camera's distortion.
    """

    def __init__(self, intrinsics: CameraIntrinsics, lens: BrownConrady) -> None:
        self.intrinsics = intrinsics
        height, width = intrinsics.shape
        rows, columns = np.mgrid[0:height, 0:width].astype(float)
        x = (columns - intrinsics.cx) / intrinsics.fx
        y = (rows - intrinsics.cy) / intrinsics.fy
        xd, yd = lens.distort(x, y)
        u = np.rint(xd * intrinsics.fx + intrinsics.cx)
        v = np.rint(yd * intrinsics.fy + intrinsics.cy)
        inside = (u >= 0) & (u < width) & (v >= 0) & (v < height)
        self._inside = inside
        self._source = np.where(inside, v * width + u, 0).astype(np.intp)

    def apply(self, raw: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """The pinhole image (height, width) of ``raw`` (the real camera's), times
        ``scale``."""
        flat = np.asarray(raw).reshape(-1)
        image = flat[self._source].astype(float) * scale
        image[~self._inside] = 0.0
        return image


@dataclass(frozen=True, slots=True)
class KinectImageModel:
    """A raw Kinect frame (uint16 mm) -> its depth image [m] on the pinhole camera, 0
    where there is no reading or it is beyond ``max_depth`` [m]; picklable."""

    undistortion: Undistortion
    max_depth: float

    def apply(self, raw: np.ndarray) -> np.ndarray:
        image = self.undistortion.apply(raw, MILLIMETRE)
        image[image > self.max_depth] = 0.0
        return image


def _import_pyk4a() -> Any:
    try:
        return importlib.import_module("pyk4a")
    except ImportError as error:
        raise BackendError(
            "KinectDepthCamera needs the pyk4a package (pip install pyk4a) and the Azure "
            f"Kinect Sensor SDK (or Orbbec's K4A wrapper for a Femto Bolt): {error}"
        ) from None


class KinectDepthCamera(DepthCamera):
    """An Azure Kinect DK's depth stream, as the player's :class:`DepthCamera`.

    Args:
        robot: the robot model (its ``camera_frame`` is this camera's optical frame).
        config: device and timeout.
        device: a not yet started ``pyk4a.PyK4A`` (default: one made from ``config``);
            tests pass a stand-in with the same calls.
        depth_calibration: the key of the depth camera's calibration
            (default: ``pyk4a.CalibrationType.DEPTH``).

    Raises:
        BackendError: pyk4a or the device is missing, or the calibration is unusable.
    """

    def __init__(
        self,
        robot: RobotModel,
        config: KinectConfig = KinectConfig(),
        device: Any = None,
        depth_calibration: Any = None,
    ) -> None:
        self.robot, self.config = robot, config
        if device is None or depth_calibration is None:
            pyk4a = _import_pyk4a()
            depth_calibration = pyk4a.CalibrationType.DEPTH
        if device is None:
            device = pyk4a.PyK4A(
                pyk4a.Config(
                    color_resolution=pyk4a.ColorResolution.OFF,
                    depth_mode=pyk4a.DepthMode.NFOV_UNBINNED,
                    camera_fps=pyk4a.FPS.FPS_30,
                    synchronized_images_only=False,
                ),
                device_id=config.device_id,
            )
        self._device = device
        try:
            device.start()
            matrix = np.asarray(device.calibration.get_camera_matrix(depth_calibration))
            lens = BrownConrady.from_opencv(
                device.calibration.get_distortion_coefficients(depth_calibration)
            )
            first = self._capture()
            if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)) or matrix[0, 0] <= 0:
                raise BackendError(f"KinectDepthCamera: unusable camera matrix {matrix.tolist()}")
        except Exception as error:  # the SDK's own errors too: no device, no calibration
            self.close()  # a started device is stopped again
            if isinstance(error, BackendError | SensorError):
                raise
            raise BackendError(f"KinectDepthCamera: the device did not start: {error}") from None
        height, width = first.shape
        self.intrinsics = CameraIntrinsics(
            width, height, float(matrix[0, 0]), float(matrix[1, 1]),
            float(matrix[0, 2]), float(matrix[1, 2]),
        )  # fmt: skip
        self._model = KinectImageModel(Undistortion(self.intrinsics, lens), config.max_depth)

    def _capture(self) -> np.ndarray:
        """The next raw depth frame (uint16 mm).

        Raises:
            SensorError: no frame within the timeout, or a frame without depth.
        """
        timeout_ms = round(self.config.timeout * 1e3)
        device = self._device
        try:
            capture = device.get_capture(timeout=timeout_ms)
        except Exception as error:  # pyk4a.K4ATimeoutException, K4AException
            raise SensorError(
                f"Kinect: no depth frame within {timeout_ms} ms ({type(error).__name__}: {error})"
            ) from None
        # The SDK queues captures oldest first: take the newest (its pose is now's).
        for _ in range(_MAX_QUEUED):
            try:
                capture = device.get_capture(timeout=0)
            except Exception:  # noqa: BLE001 - the queue is empty: this one is the newest
                break
        depth = getattr(capture, "depth", None)
        if depth is None or np.ndim(depth) != 2:
            raise SensorError("Kinect: a capture without a depth image")
        return np.asarray(depth)

    def capture(self) -> np.ndarray:
        """The next raw frame (uint16 mm, the lens's own geometry): cheap, so the
        resampling (:meth:`image_model`) may run beside the loop."""
        return self._capture()

    def image_model(self) -> KinectImageModel:
        """Raw frame -> depth image [m] on the pinhole camera :attr:`intrinsics`."""
        return self._model

    def latest_image(self) -> np.ndarray:
        """The next depth frame [m] on the pinhole camera :attr:`intrinsics`, 0 where there
        is no reading or it is beyond ``max_depth``."""
        return self._model.apply(self._capture())

    def close(self) -> None:
        """Stop the device (safe to call twice)."""
        device, self._device = getattr(self, "_device", None), None
        if device is not None:
            with contextlib.suppress(Exception):  # closing: nothing more to do
                device.stop()
