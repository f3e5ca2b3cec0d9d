"""``missions/climb.toml``: from the bottom tray up through both manways to the top one,
in one physics episode (the *up* entries and their pre/post motions, joined by walks)."""

from __future__ import annotations

import pytest

from player.mission.mission_file import MISSIONS_DIR
from player.mission.states import MissionState
from tests.player.mission.mission_runs import Run, run_mission

pytestmark = [pytest.mark.slow, pytest.mark.longest]


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    folder = tmp_path_factory.mktemp("climb") / "run"
    return run_mission(folder, "--mission", str(MISSIONS_DIR / "climb.toml"))


def test_the_climb_completes_bottom_to_top(run: Run) -> None:
    assert run.code == 0, run.out[-3000:] + run.err[-3000:]
    summary = run.summary
    assert summary["success"] and summary["trays_inspected"] == [2, 1, 0]
    assert summary["min_h1"] >= 0.0 and summary["min_h2"] >= 0.0
    assert summary["unsafe_footholds"] == 0 and not summary["fell"]


def test_the_climb_plays_up_twice_and_every_motion_passes(run: Run) -> None:
    transitions = run.summary["transitions"]
    names = [(t["name"], t["tray"]) for t in transitions]
    assert names == [(f"{k}up", tray) for tray in (1, 0) for k in ("pre_", "", "post_")]
    assert all(t["success"] for t in transitions), transitions
    # no search for the hole overhead: up goes from the manway waypoint to the ready spot
    states = [s["state"] for s in run.summary["states"]]
    assert states.count(MissionState.SEARCHING.value) == 3  # once on each tray
