"""Manway -> world mapping of base poses and contact forces, checked against pinocchio SE3."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import library
from library import ColumnMismatchError, FrameError, trajectory_in_world, transform_trajectory
from library.frames import quaternion_from_rotation, quaternion_multiply


def pose(q: np.ndarray) -> pin.SE3:
    return pin.XYZQUATToSE3(q[:7])


def test_manway_origin_maps_to_the_manway_centre(trajectory, column):
    q = trajectory.q.copy()
    q[:, :3] = 0.0
    at_origin = library.Trajectory(
        **{
            **{
                f: getattr(trajectory, f)
                for f in ("metadata", "t", "v", "tau", "contact_forces", "schedule")
            },
            "q": q,
        }
    )
    for index in range(column.n_trays):
        world = trajectory_in_world(at_origin, column, index)
        expected = column.manway_center_in_world(index)
        np.testing.assert_allclose(
            world.q[:, :3], np.tile(expected, (trajectory.n_knots, 1)), rtol=0, atol=1e-15
        )
        assert world.frame == f"world:tray{index}"


@pytest.mark.parametrize("index", [0, 1, 2])
def test_base_poses_and_forces_follow_the_manway_transform(trajectory, column, index):
    world = trajectory_in_world(trajectory, column, index)
    transform = pin.SE3(column.transform_manway_to_world(index))
    for k in range(trajectory.n_knots):
        expected = transform * pose(trajectory.q[k])
        assert np.allclose(pose(world.q[k]).homogeneous, expected.homogeneous, atol=1e-12)
        np.testing.assert_allclose(
            world.contact_forces[k], trajectory.contact_forces[k] @ transform.rotation.T, atol=1e-12
        )
    np.testing.assert_allclose(np.linalg.norm(world.q[:, 3:7], axis=1), 1.0, atol=1e-15)
    assert world.q[:, 7:].tobytes() == trajectory.q[:, 7:].tobytes()
    for key in ("t", "v", "tau"):
        assert getattr(world, key).tobytes() == getattr(trajectory, key).tobytes()


def test_general_rigid_transform_matches_pinocchio(trajectory):
    rng = np.random.default_rng(5)
    for _ in range(5):
        transform = pin.SE3.Random()
        world = transform_trajectory(trajectory, transform.homogeneous, "world:test")
        for k in rng.choice(trajectory.n_knots, 4, replace=False):
            expected = transform * pose(trajectory.q[k])
            assert np.allclose(pose(world.q[k]).homogeneous, expected.homogeneous, atol=1e-12)


def test_quaternion_helpers_match_pinocchio():
    rng = np.random.default_rng(2)
    rotations = [pin.SE3.Random().rotation for _ in range(50)]
    # near-half-turns exercise the branches where the trace is negative
    rotations += [
        pin.exp3(np.pi * axis / np.linalg.norm(axis)) for axis in rng.normal(size=(10, 3))
    ]
    for R in rotations:
        quat = quaternion_from_rotation(R)
        assert quat[3] >= 0.0
        np.testing.assert_allclose(pin.Quaternion(quat).matrix(), R, atol=1e-12)
    a, b = pin.Quaternion(rotations[0]), pin.Quaternion(rotations[1])
    np.testing.assert_allclose(
        quaternion_multiply(a.coeffs(), b.coeffs()), (a * b).coeffs(), atol=1e-15
    )


def test_refusals(tmp_path, trajectory, column):
    world = trajectory_in_world(trajectory, column, 0)
    with pytest.raises(FrameError, match=r"world:tray0"):
        library.save(world, tmp_path)
    with pytest.raises(FrameError, match=r"already in frame"):
        trajectory_in_world(world, column, 1)
    with pytest.raises(FrameError, match=r"tray index 3 outside 0\.\.2"):
        trajectory_in_world(trajectory, column, 3)
    scaled = np.diag([2.0, 1.0, 1.0, 1.0])
    with pytest.raises(FrameError, match=r"not a rigid motion"):
        transform_trajectory(trajectory, scaled, "world")
    mirrored = np.diag([-1.0, 1.0, 1.0, 1.0])
    with pytest.raises(FrameError, match=r"not a rigid motion"):
        transform_trajectory(trajectory, mirrored, "world")


def test_a_tray_with_a_different_manway_is_refused_by_name(trajectory, column):
    trays = list(column.trays)
    trays[1] = dataclasses.replace(
        trays[1], manway=dataclasses.replace(trays[1].manway, length=trays[1].manway.length + 0.1)
    )
    mixed = dataclasses.replace(column, trays=tuple(trays), source="mixed.toml")
    trajectory_in_world(trajectory, mixed, 0)  # tray 0's manway is the one it was made for
    with pytest.raises(ColumnMismatchError, match=r"down: .*tray 1 of mixed\.toml: manway_length"):
        trajectory_in_world(trajectory, mixed, 1)
