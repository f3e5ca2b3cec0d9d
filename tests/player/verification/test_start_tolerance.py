"""A transition started off its first knot passes every verify criterion (within 2 cm in
x and y and 5 deg in yaw), and one started beyond the tolerance refuses to move.

One physics episode per (entry, offset), run once for the module through tray 0's manway,
judged by the same criteria as ``python -m player verify``.
"""

from __future__ import annotations

import numpy as np
import pytest

from models import RobotModel, default_column
from player.behaviours import PlaybackConfig
from player.trials import play_transition
from player.verification.criteria import VerifyCriteria, judge

pytestmark = pytest.mark.slow
DEG = np.pi / 180.0
# (forward [m], left [m], yaw [rad]) in the frame of the motion's heading: the corners of
# the box the walked approach leaves (1 cm, 2 deg), where the offsets add up
OFFSETS = (
    (0.01, 0.01, 2 * DEG),
    (0.01, -0.01, -2 * DEG),
    (-0.01, 0.01, -2 * DEG),
    (-0.01, -0.01, 2 * DEG),
)
ENTRIES = ("down", "up")


@pytest.fixture(scope="module")
def outcomes():
    robot, column = RobotModel(), default_column()
    return {
        (name, offset): play_transition(robot, column, name, 0, start_offset=offset)
        for name in ENTRIES
        for offset in OFFSETS
    }


@pytest.mark.parametrize("offset", OFFSETS, ids=lambda o: f"{o[0]:+.2f},{o[1]:+.2f},{o[2]:+.2f}")
@pytest.mark.parametrize("name", ENTRIES)
def test_an_offset_start_passes_every_criterion(outcomes, name, offset):
    measured, failed = judge(outcomes[(name, offset)], VerifyCriteria())
    assert not failed, (name, offset, failed)
    assert measured["base_from_plan"] <= 0.05


def test_a_start_beyond_the_tolerance_does_not_move_the_robot():
    robot, column = RobotModel(), default_column()
    bound = PlaybackConfig().start_tolerance.position
    # backwards, onto solid plate (forwards the front feet would stand over the hole)
    outcome = play_transition(robot, column, "down", 0, start_offset=(-bound - 0.01, 0.0, 0.0))
    assert "beyond the start tolerance" in outcome.fault
    assert "re-approach" in outcome.fault
    # the runner held the measured stance: the robot is still on the upper plate
    assert np.all(np.abs(outcome.feet_heights - column.trays[0].height) < 0.01)
