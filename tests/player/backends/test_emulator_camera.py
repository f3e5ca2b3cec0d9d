"""The emulator's depth camera over loopback TCP: the same intrinsics and render as the
simulator's own camera, the sensor's noise added on the client, and a missing server
named."""

import numpy as np
import pytest

from models import RobotModel, default_column
from player.backends.a1_emulator import A1Emulator, EmulatorConfig
from player.backends.emulator_camera import EmulatorDepthCamera
from player.exceptions import BackendError
from player.perception.camera_check import check_camera


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def test_frames_over_tcp_are_the_simulators_render_and_pass_the_camera_check(robot):
    column = default_column()
    with A1Emulator(column, robot, EmulatorConfig(port=0)) as emulator:
        emulator.start(max_seconds=60.0)
        camera = EmulatorDepthCamera(robot, emulator.camera.address, seed=4)
        try:
            assert camera.intrinsics == emulator.sim.depth_camera.intrinsics
            clean = camera.capture()
            images = [camera.latest_image() for _ in range(5)]
        finally:
            camera.close()
        emulator.stop()  # the render below is the serve thread's no more
        truth = emulator.sim.true_state().q
        served = emulator.camera.frames_served
    assert served == 6
    assert clean.shape == camera.intrinsics.shape and (clean > 0).mean() > 0.9
    assert not np.array_equal(images[0], images[1])  # noise drawn on the client, per frame
    check = check_camera(
        images, camera.transform_camera_to_world(truth), camera.intrinsics, column, 0,
        known_pose=True,
    )  # fmt: skip
    assert check.ok, check.failures


def test_no_server_is_named(robot):
    with pytest.raises(BackendError, match="no emulator camera on 127.0.0.1:1"):
        EmulatorDepthCamera(robot, ("127.0.0.1", 1), timeout=0.5)
    with pytest.raises(ValueError, match="loopback"):
        EmulatorDepthCamera(robot, ("192.168.123.10", 8008))
