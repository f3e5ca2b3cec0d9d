"""The default route with the top manway turned away from 90 deg (and moved 1-2 in): the
route follows the manway (work frame), the path planner takes the walk round the filter's
ellipse, and every waypoint is reached within 5 cm with h1, h2 >= 0 at the measured base.
Without the planner, the filter stalled beside the ellipse short of two waypoints."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from models.column import DEFAULT_COLUMN_FILE
from player.mission.mission_file import DEFAULT_MISSION_FILE
from tests.player.mission.mission_runs import Run, run_mission, write_mission

pytestmark = pytest.mark.slow

WAYPOINT_TOLERANCE = 0.05  # [m]
# yaw [deg] -> centre [in]: the two ends of the yaws the mission validation accepts (60 to
# 105 deg), beside the default 90 deg at (10, 0) that every other mission test plays. (75 deg
# at (10, 2) in passed too, until session 13; it was dropped to keep `make test` inside CI's
# 30 minutes when the robot-backend mission grew a crossing.)
MANWAYS = {
    60: (11.0, 1.0),
    105: (11.0, -1.0),
}


def _rotated_column(folder: Path, yaw: float, center: tuple[float, float]) -> Path:
    text = DEFAULT_COLUMN_FILE.read_text()
    first = 'manway_center = ["10 in", "0 in"]\nmanway_yaw = "90 deg"'
    assert first in text
    text = text.replace(
        first, f'manway_center = ["{center[0]} in", "{center[1]} in"]\nmanway_yaw = "{yaw} deg"', 1
    )
    path = folder / f"yaw{yaw}.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module", params=sorted(MANWAYS))
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Run:
    yaw = request.param
    folder = tmp_path_factory.mktemp(f"yaw{yaw}")
    column = _rotated_column(folder, yaw, MANWAYS[yaw])
    route = tomllib.loads(DEFAULT_MISSION_FILE.read_text())["inspect"][0]["waypoints"]
    mission = write_mission(
        folder / "top_tray.toml",
        f'direction = "down"\nstart_pose = ["-22 in", "0 in", "0 deg"]\n'
        f"safe_location = [0.75, 0.0]\n[[inspect]]\ntray = 0\nwaypoints = {route}\n",
        column=column,
    )
    return run_mission(folder / "run", "--mission", str(mission))


def test_every_waypoint_is_reached_safely(run: Run) -> None:
    assert run.code == 0, run.out[-3000:] + run.err[-3000:]
    summary = run.summary
    reached = [w for w in summary["waypoints"] if w["tray"] == 0]
    assert len(reached) == 5  # four waypoints and the safe location
    assert max(w["distance"] for w in reached) < WAYPOINT_TOLERANCE, reached
    assert summary["min_h1"] >= 0.0 and summary["min_h2"] >= 0.0, summary
    assert summary["unsafe_footholds"] == 0
