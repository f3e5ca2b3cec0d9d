"""What every chained episode must show (shared by the down and up modules)."""

from __future__ import annotations

import contextlib
import io

from player.__main__ import main

STAGES = ("walk in", "pre_{d}", "{d}", "post_{d}", "walk out")


def check_every_stage_passed(stages, direction: str) -> None:
    names = [s.name for s in stages]
    assert names == [n.format(d=direction) for n in STAGES], [(s.name, s.failures) for s in stages]
    for stage in stages:
        assert stage.ok, (stage.name, stage.failures)
    # one episode: each stage starts when the one before ended, no teleport between
    for before, after in zip(stages, stages[1:], strict=False):
        assert after.start_time == before.end_time


def check_pre_and_post_kept_their_support(stages) -> None:
    for stage in stages[1:4:2]:  # pre and post
        assert stage.measured["support_margin"] >= 0.01
        assert stage.measured["foot_slip"] <= 0.01
    for stage in stages[1:4]:
        assert stage.measured["unscheduled_contact"] == 0.0
        assert stage.measured["time_over_torque_limit"] <= 0.005
    assert stages[-1].measured["distance_to_goal"] <= 0.05


def run_command(folder, direction: str) -> tuple[int, str, object]:
    """``python -m player transition DIRECTION --chain --tray 0``: (exit code, stdout, log)."""
    log = folder / f"{direction}0.mcap"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["transition", direction, "--chain", "--tray", "0", "--log", str(log)])
    return code, out.getvalue(), log


def check_the_command_passed(command, direction: str) -> None:
    code, text, log = command
    assert code == 0, text
    for stage in STAGES:
        assert f"   {stage.format(d=direction)}" in text
    assert text.count("PASS") == 5 and "every stage passed" in text
    assert log.stat().st_size > 0
