"""``python -m player transition up --chain``: walking on the lower tray, the walker to
the transition-ready spot, pre_up, up, post_up, and walking on the upper tray, in one
MuJoCo episode, up to tray 0 (by the command) and tray 1 (by ``play_chain``)."""

from __future__ import annotations

import pytest

from models import RobotModel
from models.column import default_column
from player.chain import play_chain
from tests.player.chain.chain_checks import (
    check_every_stage_passed,
    check_pre_and_post_kept_their_support,
    check_the_command_passed,
    run_command,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def command(tmp_path_factory):
    return run_command(tmp_path_factory.mktemp("chain"), "up")


@pytest.fixture(scope="module")
def tray1():
    return play_chain(RobotModel(), default_column(), "up", 1)


def test_the_command_passes_every_stage_and_says_so(command):
    check_the_command_passed(command, "up")


def test_tray_1_passes_every_stage_in_one_episode(tray1):
    check_every_stage_passed(tray1, "up")
    check_pre_and_post_kept_their_support(tray1)
