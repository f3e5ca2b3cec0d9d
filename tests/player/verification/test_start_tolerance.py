"""*down* started from every corner of the start tolerance's box (2 cm forward or back,
2 cm left or right, 5 deg either way) passes every verify criterion, and one started
beyond the box refuses to move. (*up*: test_start_tolerance_up.py, so that the two run on
both cores.)

One physics episode per corner, run once for the module through tray 0's manway, judged
by the same criteria as ``python -m player verify``.
"""

from __future__ import annotations

import numpy as np
import pytest

from models import RobotModel, default_column
from player.behaviours import PlaybackConfig
from player.trials import play_transition
from tests.player.verification.start_offsets import BOX, CORNERS, corner_id, play_corners

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def outcomes():
    return play_corners("down")


def test_the_box_is_the_one_the_issue_asks_for():
    assert (BOX.forward, BOX.left, np.rad2deg(BOX.yaw)) == pytest.approx((0.02, 0.02, 5.0))


@pytest.mark.parametrize("offset", CORNERS, ids=corner_id)
def test_an_offset_start_passes_every_criterion(outcomes, offset):
    measured, failed = outcomes[offset]
    assert not failed, (offset, failed)
    assert measured["base_from_plan"] <= 0.05


def test_a_start_beyond_the_tolerance_does_not_move_the_robot():
    robot, column = RobotModel(), default_column()
    bound = PlaybackConfig().start_tolerance.forward
    # backwards, onto solid plate (forwards the front feet would stand over the hole)
    outcome = play_transition(robot, column, "down", 0, start_offset=(-bound - 0.01, 0.0, 0.0))
    assert "beyond the start tolerance" in outcome.fault
    assert "re-approach" in outcome.fault
    # the runner held the measured stance: the robot is still on the upper plate
    assert np.all(np.abs(outcome.feet_heights - column.trays[0].height) < 0.01)
