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
