"""``python -m player transition down --chain``: walking on the upper tray, the walker to
the transition-ready spot, pre_down, down, post_down, and walking on the lower tray, in
one MuJoCo episode, through tray 0 (by the command) and tray 1 (by ``play_chain``)."""

from __future__ import annotations

import contextlib
import io

import pytest

from models import RobotModel
from models.column import default_column
from player.__main__ import main
from player.chain import play_chain
from tests.player.chain.chain_checks import (
    check_every_stage_passed,
    check_pre_and_post_kept_their_support,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def command(tmp_path_factory):
    log = tmp_path_factory.mktemp("chain") / "down0.mcap"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["transition", "down", "--chain", "--tray", "0", "--log", str(log)])
    return code, out.getvalue(), log


@pytest.fixture(scope="module")
def tray1():
    return play_chain(RobotModel(), default_column(), "down", 1)


def test_the_command_passes_every_stage_and_says_so(command):
    code, text, log = command
    assert code == 0, text
    for stage in ("walk in", "pre_down", "down", "post_down", "walk out"):
        assert f"   {stage}" in text
    assert text.count("PASS") == 5 and "every stage passed" in text
    assert log.stat().st_size > 0


def test_tray_1_passes_every_stage_in_one_episode(tray1):
    check_every_stage_passed(tray1, "down")
    check_pre_and_post_kept_their_support(tray1)
