"""The mission's manway search in MuJoCo: the robot stands at its start pose, looks with
its (noisy, simulated) depth camera and averages 100 detections."""

import math

import numpy as np
import pytest

from models.column import default_column
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.behaviours import Hold, SearchManway, Status
from player.locomotion import LocomotionStack
from player.mission import ManwaySearch
from player.perception import ManwayEstimate
from player.runner import Runner


def test_search_from_the_start_pose_finds_the_manway_within_2_cm():
    column = default_column()
    robot = RobotModel()
    with MujocoBackend(column, robot) as backend:
        camera = backend.depth_camera
        state = backend.reset().true_state
        hold = Hold(robot)
        hold.start(state, backend.dt)
        search = ManwaySearch(robot, column, 0, camera.intrinsics)
        result = None
        while result is None:
            state = backend.step(hold.tick(state)).true_state
            result = search.step(state, camera)
    assert isinstance(result, ManwayEstimate), result
    # 100 detections averaged, at most 2 of them rejected as outliers (> 3 cm off)
    assert result.n_samples >= 98 and search.images >= 100
    truth = column.manway_vertices_in_world(0)
    gaps = np.linalg.norm(truth[:, None, :] - result.vertices_in_world[None, :, :2], axis=2)
    assert gaps.min(axis=1).max() < 0.02
    assert np.linalg.norm(result.tray_center_in_world[:2] - column.center) < 0.02


@pytest.mark.slow
def test_search_sweeping_the_body_yaw_finds_the_manway():
    """The paper's search motion: the standing robot yaws its body +-0.3 rad every 2 s under
    the whole-body controller while the camera collects the 100 measurements; then it
    turns back to its heading."""
    column = default_column()
    robot = RobotModel()
    yaws = []

    def record(state, _command):
        x, y, z, w = state.q[3:7]
        yaws.append(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
        assert state.q[2] - column.trays[0].height > 0.2

    with MujocoBackend(column, robot) as backend:
        runner = Runner(backend, robot, on_tick=record)
        runner.reset()
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        camera = backend.depth_camera
        search = SearchManway(stack, ManwaySearch(robot, column, 0, camera.intrinsics), camera)
        outcome = runner.run(search)
    assert outcome.ok, outcome.reason
    assert search.status is Status.DONE
    assert min(yaws) < -0.25 and max(yaws) > 0.25  # the body really swept
    assert abs(yaws[-1]) < 0.02  # and faces its heading again
    result = search.result
    assert isinstance(result, ManwayEstimate), result
    truth = column.manway_vertices_in_world(0)
    gaps = np.linalg.norm(truth[:, None, :] - result.vertices_in_world[None, :, :2], axis=2)
    assert gaps.min(axis=1).max() < 0.02
