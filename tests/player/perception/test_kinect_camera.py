"""The Azure Kinect's depth camera through a stand-in for ``pyk4a``: the lens's distortion
removed (checked pixel by pixel against the model written out here), millimetres to
metres, timeouts as sensor faults, a missing package named; and a MuJoCo view seen through
a distorting lens passes the camera check once resampled."""

import sys
from types import SimpleNamespace

import numpy as np
import pytest

from player.backends.kinect_camera import (
    BrownConrady,
    KinectConfig,
    KinectDepthCamera,
    Undistortion,
)
from player.exceptions import BackendError, SensorError
from player.perception.camera_check import check_camera
from player.perception.camera_intrinsics import CameraIntrinsics

# Of the size of an Azure Kinect NFOV calibration (rational model, OpenCV order)
OPENCV = np.array([0.55, -0.05, 1e-4, -2e-4, 0.002, 0.9, 0.05, 0.01])
PINHOLE = CameraIntrinsics(64, 48, 50.0, 50.0, 31.5, 23.5)


def distorted(x: float, y: float) -> tuple[float, float]:
    """The rational model with OPENCV's coefficients, scalar, written out once more."""
    k1, k2, p1, p2, k3, k4, k5, k6 = OPENCV
    r2 = x * x + y * y
    radial = (1 + k1 * r2 + k2 * r2**2 + k3 * r2**3) / (1 + k4 * r2 + k5 * r2**2 + k6 * r2**3)
    return (
        x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
        y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y,
    )


def test_each_pinhole_pixel_takes_the_real_pixel_its_ray_lands_on():
    undistortion = Undistortion(PINHOLE, BrownConrady.from_opencv(OPENCV))
    height, width = PINHOLE.shape
    raw = np.arange(height * width, dtype=np.uint16).reshape(height, width) + 1  # ids
    image = undistortion.apply(raw)
    checked = 0
    for v in range(height):
        for u in range(width):
            x, y = (u - PINHOLE.cx) / PINHOLE.fx, (v - PINHOLE.cy) / PINHOLE.fy
            xd, yd = distorted(x, y)
            ud, vd = round(xd * PINHOLE.fx + PINHOLE.cx), round(yd * PINHOLE.fy + PINHOLE.cy)
            if 0 <= ud < width and 0 <= vd < height:
                assert image[v, u] == raw[vd, ud]
                checked += 1
            else:
                assert image[v, u] == 0.0  # outside the real image: no reading
    assert checked > 0.5 * height * width


def test_without_distortion_the_image_is_the_raw_one_in_metres():
    undistortion = Undistortion(PINHOLE, BrownConrady.from_opencv(np.zeros(8)))
    raw = np.random.default_rng(0).integers(0, 4000, PINHOLE.shape).astype(np.uint16)
    np.testing.assert_allclose(undistortion.apply(raw, 1e-3), raw * 1e-3)


class StandIn:
    """The calls of ``pyk4a.PyK4A`` the camera makes, with the SDK's queue of captures:
    ``deliver`` queues frames, ``get_capture`` hands out the oldest, or times out."""

    def __init__(self, matrix, coefficients):
        self.queue: list[np.ndarray] = []
        self.calibration = SimpleNamespace(
            get_camera_matrix=lambda kind: matrix if kind == "DEPTH" else None,
            get_distortion_coefficients=lambda kind: coefficients if kind == "DEPTH" else None,
        )
        self.started = self.stopped = False
        self.timeouts: list[int] = []

    def deliver(self, *frames):
        self.queue.extend(frames)

    def start(self):
        self.started = True

    def stop(self):
        self.stopped = True

    def get_capture(self, timeout):
        self.timeouts.append(timeout)
        if not self.queue:
            raise TimeoutError("K4A_WAIT_RESULT_TIMEOUT")
        return SimpleNamespace(depth=self.queue.pop(0))


def matrix_of(intrinsics: CameraIntrinsics) -> np.ndarray:
    return np.array([[intrinsics.fx, 0, intrinsics.cx], [0, intrinsics.fy, intrinsics.cy],
                     [0, 0, 1.0]])  # fmt: skip


def test_the_newest_frame_becomes_metres_and_a_missing_one_is_a_sensor_fault(default_scene):
    old = np.full(PINHOLE.shape, 1000, np.uint16)
    frame = np.full(PINHOLE.shape, 1500, np.uint16)
    frame[0, 0], frame[1, 1] = 0, 5000  # no reading; beyond the mode's range
    device = StandIn(matrix_of(PINHOLE), np.zeros(8))
    device.deliver(old)  # the first frame sizes the image
    camera = KinectDepthCamera(default_scene.robot, KinectConfig(timeout=0.05), device, "DEPTH")
    assert device.started and camera.intrinsics == PINHOLE
    device.deliver(old, old, frame)  # queued since the last read: the newest is taken
    image = camera.latest_image()
    assert image[5, 5] == pytest.approx(1.5) and image[0, 0] == 0.0 and image[1, 1] == 0.0
    assert not device.queue
    with pytest.raises(SensorError, match="no depth frame within 50 ms"):
        camera.latest_image()
    camera.close()
    camera.close()
    assert device.stopped


def test_a_device_that_fails_to_start_is_stopped_and_named(default_scene):
    device = StandIn(np.zeros((3, 3)), np.zeros(8))
    device.deliver(np.zeros(PINHOLE.shape, np.uint16))
    with pytest.raises(BackendError, match="unusable camera matrix"):
        KinectDepthCamera(default_scene.robot, KinectConfig(), device, "DEPTH")
    assert device.started and device.stopped
    with pytest.raises(ValueError, match="KinectConfig.timeout must be > 0"):
        KinectConfig(timeout=0.0)


def test_without_pyk4a_the_camera_names_the_package(monkeypatch, default_scene):
    monkeypatch.setitem(sys.modules, "pyk4a", None)  # import pyk4a -> ImportError
    with pytest.raises(BackendError, match=r"pip install pyk4a"):
        KinectDepthCamera(default_scene.robot)


def inverse_distortion(intrinsics, lens, iterations=20):
    """For each real pixel, the pinhole pixel whose ray the lens images there (fixed-point
    iteration, as OpenCV's undistortPoints)."""
    rows, columns = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width].astype(float)
    xd, yd = (columns - intrinsics.cx) / intrinsics.fx, (rows - intrinsics.cy) / intrinsics.fy
    x, y = xd.copy(), yd.copy()
    for _ in range(iterations):
        ex, ey = lens.distort(x, y)
        x, y = x + (xd - ex), y + (yd - ey)
    return np.rint(y * intrinsics.fy + intrinsics.cy), np.rint(x * intrinsics.fx + intrinsics.cx)


def test_a_view_through_a_distorting_lens_passes_the_camera_check(default_scene):
    """MuJoCo's pinhole render, bent by a lens of the Kinect's size of distortion and
    given in millimetres as the device would, comes back as a depth image that passes."""
    x, y, yaw = default_scene.column.robot_start
    view = default_scene.view(x, y, yaw, tray=0)
    intrinsics = default_scene.renderer.intrinsics
    lens = BrownConrady.from_opencv(0.3 * OPENCV)  # a 640-wide view reaches r ~ 0.6
    v, u = inverse_distortion(intrinsics, lens)
    inside = (u >= 0) & (u < intrinsics.width) & (v >= 0) & (v < intrinsics.height)
    raw = np.zeros(intrinsics.shape, np.uint16)
    clean_mm = np.rint(view.clean * 1e3)
    raw[inside] = clean_mm[v[inside].astype(int), u[inside].astype(int)]
    coefficients = 0.3 * OPENCV
    device = StandIn(matrix_of(intrinsics), coefficients)
    device.deliver(raw)
    camera = KinectDepthCamera(default_scene.robot, KinectConfig(), device, "DEPTH")
    images = []
    for _ in range(6):
        device.deliver(raw)
        images.append(camera.latest_image())
    both = (images[0] > 0) & (view.clean > 0)
    assert both.mean() > 0.8
    assert np.median(np.abs(images[0][both] - view.clean[both])) < 2e-3
    check = check_camera(
        images, view.transform_camera_to_world, intrinsics, default_scene.column, 0,
        known_pose=True,
    )  # fmt: skip
    assert check.ok, check.failures
    # the raw frames, unresampled, put the hole in the wrong place
    bent = check_camera(
        [raw * 1e-3] * 6, view.transform_camera_to_world, intrinsics, default_scene.column, 0,
        known_pose=True,
    )  # fmt: skip
    assert not bent.ok and bent.detections == 6  # found, but measured 2 cm short
    assert bent.length_error < -0.015
    assert any("depth scale and intrinsics" in failure for failure in bent.failures)
