"""Per tray the heading that keeps the contacts on solid plate; the geometry a verdict binds."""

from __future__ import annotations

import tomllib

import pytest

import library
from models import RobotModel, default_column
from models.column import DEFAULT_COLUMN_FILE, column_from_dict
from player.verification.geometry import motion_geometry
from player.verification.heading import HeadingError, choose_heading, heading_problems


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def _column(**changes):
    raw = tomllib.loads(DEFAULT_COLUMN_FILE.read_text())
    for key, value in changes.items():
        if key[:4] == "tray" and key[4].isdigit():
            index, field = key[4], key[6:]
            raw["trays"][int(index)][field] = value
        else:
            raw[key] = value
    return column_from_dict(raw, "edited default column")


@pytest.mark.parametrize("name", ["down", "up"])
def test_the_manways_alternate_so_tray_1_turns_the_motion(robot, name):
    column, trajectory = default_column(), library.load(name)
    assert choose_heading(robot, column, trajectory, 0) is False
    assert choose_heading(robot, column, trajectory, 1) is True
    # The tray-0 heading at tray 1 puts the wheel in tray 2's hole (the reported fall).
    problems = heading_problems(robot, column, trajectory, 1, turned=False)
    assert any(p.startswith("wheel_contact") for p in problems), problems


def test_a_column_with_no_usable_heading_is_refused_by_name(robot):
    # Tray 1's manway right under tray 0's: the landing is in the hole either way round.
    column = _column(tray1_manway_center=["10 in", "0 in"], tray2_manway_center=["10 in", "0 in"])
    with pytest.raises(HeadingError, match=r"down at tray 0 of edited default column: no heading"):
        choose_heading(robot, column, library.load("down"), 0)


def test_the_same_geometry_around_the_motion_keeps_its_key(robot):
    column, trajectory = default_column(), library.load("down")
    at_0 = motion_geometry(robot, column, trajectory, 0, False).key()
    assert motion_geometry(robot, column, trajectory, 1, True).key() == at_0  # mirror image
    # Moving the whole column in the world changes nothing around the motion.
    moved = _column(center=[0.3, -0.2])
    assert motion_geometry(robot, moved, trajectory, 0, False).key() == at_0
    # A tray radius far beyond the motion does not bind; one near it does.
    wide = _column(tray_radius="60 in")
    assert motion_geometry(robot, wide, trajectory, 0, False).key()["upper_rim"] is None
    assert at_0["upper_rim"] is not None
    # The friction and the lower hole's place do.
    assert motion_geometry(robot, _column(friction=0.5), trajectory, 0, False).key() != at_0
    shifted = _column(tray1_manway_center=["-12 in", "0 in"])
    assert motion_geometry(robot, shifted, trajectory, 0, False).key() != at_0
