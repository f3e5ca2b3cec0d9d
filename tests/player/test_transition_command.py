"""``python -m player transition NAME``: plays a library transition in MuJoCo, logs it."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import library
from player.__main__ import main
from player.logging import read_log


def test_unknown_trajectory_is_refused_by_name(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["transition", "sideways"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "no trajectory named 'sideways'" in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_a_tray_without_a_tray_below_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["transition", "down", "--tray", "2"]) == 2
    assert "tray: 2: a transition needs a tray below it" in capsys.readouterr().err


def test_an_entry_without_a_passing_verdict_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shutil.copy(library.DATA_DIR / "up.npz", tmp_path / "up.npz")
    assert main(["transition", "up", "--library", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "error: up at tray 0: never verified" in err
    assert f"python -m player verify --library {tmp_path} --only up" in err


@pytest.mark.slow
def test_up_is_played_unverified_when_allowed_and_logged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "up.mcap"
    unverified = tmp_path / "library"  # the committed file without its verdicts
    unverified.mkdir()
    shutil.copy(library.DATA_DIR / "up.npz", unverified / "up.npz")
    args = ["transition", "up", "--library", str(unverified), "--log", str(log)]
    assert main([*args, "--allow-unverified"]) == 0
    out = capsys.readouterr().out
    assert "trunk touched a plate: no" in out and "UNVERIFIED" in out
    records = read_log(log)
    states = records["/state"]
    planned = library.load("up")
    duration = planned.t[-1] - planned.t[0]
    assert states[-1]["t"] - states[0]["t"] >= duration  # the trajectory and the settling
    assert len(states) >= 0.99 * 100.0 * duration  # at the logger's 100 Hz
    events = [e.get("text") for e in records["/event"]]
    assert events[0] == "transition start" and events[-1] == "transition end"
    assert "unverified entry used" in events


def test_chain_refuses_a_name_other_than_down_or_up(capsys):
    from player.__main__ import main

    assert main(["transition", "pre_down", "--chain"]) == 2
    assert "expected down or up" in capsys.readouterr().err


def test_chain_refuses_an_unverified_entry_before_the_robot_moves(tmp_path, capsys):
    """A library whose pre_down has no verdict: the chain does not start (exit 2)."""
    import shutil

    import library
    from player.__main__ import main

    for name in ("pre_down", "down", "post_down"):
        shutil.copy(library.DATA_DIR / f"{name}.npz", tmp_path / f"{name}.npz")
    code = main(["transition", "down", "--chain", "--library", str(tmp_path)])
    assert code == 2
    assert "pre_down" in capsys.readouterr().err
