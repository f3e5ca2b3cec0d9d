"""The transition-ready pose comes from the library entry, in the tray's heading."""

import math

import numpy as np
import pytest

import library
from models import RobotModel, default_column
from player.mission.transition_ready import transition_ready_pose


def test_the_pose_is_the_first_knot_of_down_in_front_of_the_manway():
    robot, column = RobotModel(), default_column()
    trajectory = library.load("down")
    pose = transition_ready_pose(robot, column, trajectory, 0)
    # The entry's first knot, mapped from its manway frame by the column's transform.
    start_in_manway = trajectory.q[0]
    transform = column.transform_manway_to_world(0)
    expected = transform[:2, :2] @ start_in_manway[:2] + transform[:2, 3]
    np.testing.assert_allclose(pose.position_base_in_world, expected, atol=1e-12)
    manway_yaw = math.atan2(transform[1, 0], transform[0, 0])
    x, y, z, w = start_in_manway[3:7]
    yaw_in_manway = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    heading = math.remainder(pose.yaw_base_in_world - manway_yaw - yaw_in_manway, math.tau)
    assert abs(heading) < 1e-9
    # The robot faces the manway's long side: its heading is across the long axis.
    assert abs(abs(math.remainder(yaw_in_manway, math.pi))) == pytest.approx(math.pi / 2, abs=0.05)
    assert set(pose.arm_joints) == {n for n in robot.joint_names if n.startswith("arm")}
    for name, value in pose.arm_joints.items():
        assert value == start_in_manway[robot.joint_q_index(name)]
    hole = column.manway_center_in_world(0)[:2]
    assert np.linalg.norm(pose.position_base_in_world - hole) > column.trays[0].manway.width / 2
