"""The committed transitions and the four intermediate motions built from them, once per
module (about 25 s for the four on two cores)."""

from __future__ import annotations

import pytest

import library
from models import RobotModel
from models.column import default_column
from trajopt.intermediate import INTERMEDIATE_NAMES, IntermediateConfig, build_motion
from trajopt.intermediate.entries import intermediate_targets
from trajopt.scene import ManwayScene


@pytest.fixture(scope="module")
def column():
    return default_column()


@pytest.fixture(scope="module")
def scene(column):
    return ManwayScene.from_column(column)


@pytest.fixture(scope="module")
def transitions(robot: RobotModel, column):
    return {
        name: library.load(name, robot_hash=robot.content_hash, column=column)
        for name in ("down", "up")
    }


@pytest.fixture(scope="module")
def ends(robot, scene, transitions):
    """name -> (start, target) configurations of the four motions."""
    return intermediate_targets(robot, scene, transitions["down"].q, transitions["up"].q)


@pytest.fixture(scope="module")
def motions(robot, scene, ends):
    config = IntermediateConfig()
    return {
        name: build_motion(name, robot, scene, *ends[name], config) for name in INTERMEDIATE_NAMES
    }
