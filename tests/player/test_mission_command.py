"""``python -m player mission`` end to end: perception -> perceived corners -> safe walk.

The command runs once per session (it is the expensive part); the tests read what it
printed, returned and logged, and judge safety on the measured robot against the true
geometry, not on the filter's own point or the perceived corners.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from models import default_column
from player.__main__ import main
from player.gait import FootstepPlannerConfig
from player.logging import read_log, topics
from player.safety import ManwayBarrier, SafetyFilterConfig

pytestmark = pytest.mark.slow

WAYPOINT_TOLERANCE = 0.05  # [m] measured base to each goal at arrival
CORNER_TOLERANCE = 0.02  # [m] each true manway corner to its nearest perceived one


@pytest.fixture(scope="session")
def mission(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict, str]:
    log = tmp_path_factory.mktemp("mission") / "mission.mcap"
    code = main(["mission", "--log", str(log)])
    return code, read_log(log), str(log)


def _events(records: dict, text: str) -> list[dict]:
    return [e for e in records[topics.EVENT] if e["text"] == text]


def test_the_mission_succeeds_and_reaches_every_waypoint(mission) -> None:
    code, records, _ = mission
    assert code == 0
    reached = _events(records, "reached")
    assert [e["name"] for e in reached][-1] == "approach point" and len(reached) == 5
    assert max(e["distance"] for e in reached) < WAYPOINT_TOLERANCE


def test_the_perceived_corners_are_within_2_cm(mission) -> None:
    _, records, _ = mission
    (found,) = _events(records, "manway found")
    perceived = np.array(found["vertices"]).reshape(4, 3)[:, :2]
    truth = default_column().manway_vertices_in_world(0)
    gaps = np.linalg.norm(truth[:, None, :] - perceived[None, :, :], axis=2)
    assert gaps.min(axis=1).max() < CORNER_TOLERANCE
    assert found["corner_error"] == pytest.approx(gaps.min(axis=1).max())


def test_the_measured_base_stays_outside_the_true_ellipse(mission) -> None:
    """h1 of the paper's barrier, built from the true corners, at the measured base, every
    logged state (100 Hz) while the filter runs on the perceived corners."""
    _, records, _ = mission
    (found,) = _events(records, "manway found")
    config = SafetyFilterConfig()
    column = default_column()
    truth = ManwayBarrier.from_vertices(
        column.manway_vertices_in_world(0), config.manway_margin_long, config.manway_margin_short
    )
    walking = [r for r in records[topics.STATE] if r["t"] >= found["t"]]
    assert len(walking) > 100 * 100  # > 100 s of walking, at 100 Hz
    worst = min(truth.value(np.array(r["q"][:2])) for r in walking)
    assert worst >= 0.0, worst


def test_the_landed_footholds_stay_outside_the_true_manway_box_plus_the_buffer(mission) -> None:
    _, records, _ = mission
    column = default_column()
    buffer = FootstepPlannerConfig().manway_buffer
    landed = [np.array(r["position"][:2]) for r in records[topics.LANDED]]
    assert len(landed) > 20
    worst = min(column.distance_outside_manway(0, xy) for xy in landed)
    assert worst >= buffer - 0.015, worst  # within the 1.5 cm landing error of the plan


def test_a_waypoint_out_of_time_fails_the_command(tmp_path: Path, capsys) -> None:
    code = main(["mission", "--log", str(tmp_path / "m.mcap"), "--time-per-waypoint", "3"])
    assert code == 1
    out = capsys.readouterr().out
    assert "waypoint 1 not reached in 3 s" in out
    events = read_log(tmp_path / "m.mcap")[topics.EVENT]
    assert events[-1]["text"] == "stopped"


def test_a_bad_column_file_is_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('tray_spacing = "22 parsecs"\n')
    assert main(["mission", "--column", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {bad}: ") and err.count("\n") == 1
    assert main(["mission", "--column", str(tmp_path / "missing.toml")]) == 2
    assert "no such column file" in capsys.readouterr().err
    assert main(["mission", "--speed", "3"]) == 2
    assert "unrecognized arguments: --speed 3" in capsys.readouterr().err
