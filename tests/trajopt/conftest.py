"""Shared fixtures of the optimiser's tests: the robot model and its CasADi knot functions."""

from __future__ import annotations

import pytest

from models import RobotModel
from trajopt.knot_functions import KnotFunctions


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def knots(robot: RobotModel) -> KnotFunctions:
    return KnotFunctions(robot)
