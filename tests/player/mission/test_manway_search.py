"""The mission's manway search in MuJoCo: the robot stands at its start pose, looks with
its (noisy, simulated) depth camera and averages 100 detections."""

import math

import numpy as np
import pytest

from models.column import default_column
from models.mujoco_scene import CAMERA_FOVY, CAMERA_HEIGHT, CAMERA_WIDTH
from models.robot_model import RobotModel
from player.backend import Backend
from player.exceptions import SensorError
from player.locomotion import LocomotionStack
from player.mission import ManwaySearch
from player.mujoco_backend import MujocoBackend
from player.perception import CameraIntrinsics, ManwayEstimate
from player.stand_controller import StandController

INTRINSICS = CameraIntrinsics.from_fovy(CAMERA_WIDTH, CAMERA_HEIGHT, math.radians(CAMERA_FOVY))


def test_search_from_the_start_pose_finds_the_manway_within_2_cm():
    column = default_column()
    robot = RobotModel()
    backend = MujocoBackend(column, robot)
    state = backend.reset()
    stand = StandController(robot, state.q.copy())
    search = ManwaySearch(robot, column, 0, INTRINSICS)
    result = None
    while result is None:
        state = backend.step(stand.torques(state.q, state.v))
        result = search.step(state, backend)
    backend.close()
    assert isinstance(result, ManwayEstimate), result
    assert result.n_samples == 100 and search.images >= 100
    truth = column.manway_vertices_in_world(0)
    gaps = np.linalg.norm(truth[:, None, :] - result.vertices_in_world[None, :, :2], axis=2)
    assert gaps.min(axis=1).max() < 0.02
    assert np.linalg.norm(result.tray_center_in_world[:2] - column.center) < 0.02


def test_a_backend_without_a_camera_says_so():
    class Blind(Backend):
        dt = 0.001

        def reset(self):
            raise NotImplementedError

        def step(self, tau):
            raise NotImplementedError

        def damp(self):
            raise NotImplementedError

    with pytest.raises(SensorError, match="Blind has no depth camera"):
        Blind().depth_image()


@pytest.mark.slow
def test_search_sweeping_the_body_yaw_finds_the_manway():
    """The paper's search motion: the standing robot yaws its body +-0.3 rad every 2 s under
    the whole-body controller while the camera collects the 100 measurements."""
    column = default_column()
    robot = RobotModel()
    stack = LocomotionStack.create(column, robot)
    backend, walker, controller, state = stack.backend, stack.walker, stack.controller, stack.state
    search = ManwaySearch(robot, column, 0, INTRINSICS)
    here = walker.phi.copy()
    result, yaws = None, []
    while result is None:
        walker.look_yaw, walker.look_yaw_rate = search.sweep(state.time)
        state = backend.step(controller.compute(state, walker.update(state, here)))
        x, y, z, w = state.q[3:7]
        yaws.append(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
        assert state.q[2] - column.trays[0].height > 0.2
        result = search.step(state, backend)
    backend.close()
    assert min(yaws) < -0.25 and max(yaws) > 0.25  # the body really swept
    assert isinstance(result, ManwayEstimate), result
    truth = column.manway_vertices_in_world(0)
    gaps = np.linalg.norm(truth[:, None, :] - result.vertices_in_world[None, :, :2], axis=2)
    assert gaps.min(axis=1).max() < 0.02
