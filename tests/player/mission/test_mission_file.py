"""Mission files: the committed ones load, and each kind of bad field is refused by name."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from models import default_column
from player.mission.mission_file import (
    DEFAULT_MISSION_FILE,
    MISSIONS_DIR,
    MissionConfigError,
    check_mission_in_column,
    check_route,
    load_mission,
    mission_from_dict,
    work_frame,
    work_frame_to_world,
)

GOOD = {
    "column": "../models/columns/default.toml",
    "direction": "down",
    "safe_location": [0.8, 0.0],
    "inspect": [{"tray": 0, "waypoints": [[0.554, -0.35]]}, {"tray": 1, "waypoints": []}],
}


def _with(**changes: object) -> dict:
    raw = {**GOOD, **changes}
    return {k: v for k, v in raw.items() if v is not None}


def test_the_default_mission_goes_down_three_trays() -> None:
    mission = load_mission(DEFAULT_MISSION_FILE)
    assert mission.trays == [0, 1, 2] and mission.direction == "down"
    assert mission.crossings() == [("down", 0), ("down", 1)]
    assert mission.column_file == (MISSIONS_DIR.parent / "models/columns/default.toml").resolve()
    check_mission_in_column(mission, default_column())


def test_the_climb_mission_goes_up_from_the_bottom_tray() -> None:
    mission = load_mission(MISSIONS_DIR / "climb.toml")
    assert mission.trays == [2, 1, 0] and mission.direction == "up"
    # up from tray 2 passes tray 1's manway, up from tray 1 passes tray 0's
    assert mission.crossings() == [("up", 1), ("up", 0)]
    check_mission_in_column(mission, default_column())


@pytest.mark.parametrize(
    ("raw", "field"),
    [
        (_with(direction="sideways"), "direction"),
        (_with(column=None), "column"),
        (_with(safe_location=None), "safe_location"),
        (_with(safe_location=[1.0]), "safe_location"),
        (_with(inspect=[]), "inspect"),
        (_with(inspect=[{"tray": 0}, {"tray": 2}]), "inspect[1].tray"),
        (_with(inspect=[{"tray": -1}]), "inspect[0].tray"),
        (_with(inspect=[{"tray": 0, "waypoints": [[0.5, "x"]]}]), "inspect[0].waypoints[0]"),
        (_with(inspect=[{"tray": 0, "speed": 1}]), "inspect[0].speed"),
        (_with(start_pose=[0.0, 0.0]), "start_pose"),
        (_with(parameters={"time_per_waypoint": -1.0}), "parameters.time_per_waypoint"),
        (_with(parameters={"start_retries": 1.5}), "parameters.start_retries"),
        (_with(parameters={"warp": 1.0}), "parameters.warp"),
        (_with(extra=1), "extra"),
    ],
)
def test_a_bad_field_is_named(raw: dict, field: str) -> None:
    with pytest.raises(
        MissionConfigError, match=rf"^bad\.toml: {field.replace('[', '.').replace(']', '.')}"
    ):
        mission_from_dict(raw, Path("bad.toml"))


def test_a_missing_file_and_bad_toml_are_named(tmp_path: Path) -> None:
    with pytest.raises(MissionConfigError, match="no such mission file"):
        load_mission(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("column = [")
    with pytest.raises(MissionConfigError, match="bad.toml: not valid TOML"):
        load_mission(bad)


def test_a_waypoint_in_the_hole_or_past_the_rim_is_refused() -> None:
    column = default_column()
    hole = mission_from_dict(_with(inspect=[{"tray": 0, "waypoints": [[0.0, 0.0]]}]), Path("m"))
    with pytest.raises(MissionConfigError, match=r"inspect\[0\]\.waypoints\[0\].*off the plate"):
        check_mission_in_column(hole, column)
    far = mission_from_dict(_with(safe_location=[2.0, 0.0]), Path("m"))
    with pytest.raises(MissionConfigError, match="safe_location"):
        check_mission_in_column(far, column)
    missing = mission_from_dict(_with(inspect=[{"tray": 3}]), Path("m"))
    with pytest.raises(MissionConfigError, match=r"inspect\[0\]\.tray: 3"):
        check_mission_in_column(missing, column)


def test_the_work_frame_points_from_the_hole_to_the_tray_centre() -> None:
    column = default_column()
    for tray in range(column.n_trays):
        origin, rotation = work_frame(column, tray)
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(2), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)  # a rotation, not a mirror
        centre = rotation.T @ (np.asarray(column.center) - origin)
        assert centre[0] > 0.0 and abs(centre[1]) < 1e-9  # the hole sits off-axis in x
        # 0.80 m in front of the hole, toward the centre: the robot's start on tray 0
        search = work_frame_to_world(column, tray, np.array([0.80, 0.0]))
        assert math.hypot(*(search - origin)) == pytest.approx(0.80)
    start = work_frame_to_world(column, 0, np.array([0.80, 0.0]))
    assert start == pytest.approx(np.array(column.robot_start[:2]), abs=0.02)


def test_a_waypoint_in_the_filters_ellipse_or_cut_off_is_refused_by_name() -> None:
    column = default_column()
    check_route(load_mission(DEFAULT_MISSION_FILE), column)
    # on the plate, but inside the walker's grown ellipse round the hole
    near = mission_from_dict(_with(inspect=[{"tray": 0, "waypoints": [[0.30, 0.0]]}]), Path("m"))
    with pytest.raises(
        MissionConfigError, match=r"inspect\[0\]\.waypoints\[0\].*outside the walker.s safe set"
    ):
        check_route(near, column)
    # past the filter's rim circle (still on the plate)
    edge = mission_from_dict(_with(inspect=[{"tray": 0, "waypoints": [[0.9, 0.5]]}]), Path("m"))
    with pytest.raises(MissionConfigError, match=r"inspect\[0\]\.waypoints\[0\]"):
        check_route(edge, column)
