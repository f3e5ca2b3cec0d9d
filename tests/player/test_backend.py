"""Backends refuse bad data by name: NaN sensors, bad commands, stepping before reset."""

import numpy as np
import pytest

from models import RobotModel, default_column
from models.state_conversion import _rotation_from_xyzw
from player.backend import check_state
from player.exceptions import BackendError, SensorError
from player.mujoco_backend import MujocoBackend


def test_check_state_names_the_first_bad_value():
    q, v = np.zeros(24), np.zeros(23)
    check_state(q, v)
    q[9] = np.nan
    with pytest.raises(SensorError, match=r"q\[9\] is nan"):
        check_state(q, v)
    q[9] = 0.0
    v[4] = -np.inf
    with pytest.raises(SensorError, match=r"v\[4\] is -inf"):
        check_state(q, v)


def test_mujoco_backend_refuses_bad_commands_and_damps():
    robot = RobotModel()
    backend = MujocoBackend(default_column(), robot)
    with pytest.raises(BackendError, match="before reset"):
        backend.step(np.zeros(len(robot.actuated_joint_names)))
    backend.reset()
    with pytest.raises(BackendError, match="finite"):
        backend.step(np.full(len(robot.actuated_joint_names), np.nan))
    with pytest.raises(BackendError, match="16 finite torques"):
        backend.step(np.zeros(3))
    state = backend.damp()
    assert np.all(np.isfinite(state.q))
    applied = backend.data.ctrl[backend.actuator_ids]
    assert np.all(np.abs(applied) <= robot.tau_max)


def test_rotation_from_quaternion_matches_pinocchio():
    import pinocchio as pin

    rng = np.random.default_rng(0)
    for _ in range(50):
        quat = rng.normal(size=4)
        expected = pin.Quaternion(quat / np.linalg.norm(quat)).toRotationMatrix()
        assert np.allclose(_rotation_from_xyzw(quat), expected, atol=1e-14)
