"""Column geometry: SI values, validation errors that name the field and the file."""

import math
import textwrap

import numpy as np
import pytest

from models import INCH, ColumnConfigError, default_column, load_column
from models.column import DEFAULT_COLUMN_FILE
from models.units import parse_angle, parse_length


def test_default_column_is_the_papers_in_si():
    column = default_column()
    assert column.n_trays == 3
    assert column.tray_spacing == pytest.approx(22 * 0.0254)
    assert column.tray_radius == pytest.approx(35 * 0.0254)
    assert column.friction == 0.4
    for tray in column.trays:
        assert tray.manway.length == pytest.approx(27.5 * INCH)
        assert tray.manway.width == pytest.approx(15 * INCH)
    heights = [t.height for t in column.trays]
    assert np.diff(heights) == pytest.approx([-column.tray_spacing] * 2)


def test_manways_alternate_and_stud_patterns_differ():
    column = default_column()
    centers = [np.asarray(t.manway.center_in_tray) for t in column.trays]
    assert centers[0] @ centers[1] < 0 and centers[1] @ centers[2] < 0
    assert len({frozenset(t.studs) for t in column.trays}) == column.n_trays


def test_manway_vertices_are_a_rectangle_of_the_right_size():
    column = default_column()
    vertices = column.manway_vertices_in_world(0)
    sides = np.linalg.norm(np.roll(vertices, -1, axis=0) - vertices, axis=1)
    assert sorted(sides) == pytest.approx([15 * INCH] * 2 + [27.5 * INCH] * 2)
    center = column.manway_center_in_world(0)
    assert vertices.mean(axis=0) == pytest.approx(center[:2])
    assert column.transform_manway_to_world(0)[:3, 3] == pytest.approx(center)


def test_is_on_plate():
    column = default_column()
    hole = column.manway_center_in_world(0)[:2]
    assert not column.is_on_plate(0, hole)
    assert column.is_on_plate(1, hole)  # the next tray's manway is on the other side
    assert not column.is_on_plate(0, [column.tray_radius + 0.01, 0.0])
    assert column.is_on_plate(0, column.robot_start[:2])


def test_units():
    assert parse_length("22 in") == pytest.approx(0.5588)
    assert parse_length(0.3) == 0.3
    assert parse_length("5 cm") == pytest.approx(0.05)
    assert parse_angle("90 deg") == pytest.approx(np.pi / 2)
    for bad in ("22 furlongs", "in 22", True, "nan m", None):
        with pytest.raises(ValueError):
            parse_length(bad)


def write(tmp_path, text):
    path = tmp_path / "column.toml"
    path.write_text(textwrap.dedent(text))
    return path


def with_tray_line(replace_from: str, replace_to: str, tmp_path):
    text = DEFAULT_COLUMN_FILE.read_text().replace(replace_from, replace_to, 1)
    assert text != DEFAULT_COLUMN_FILE.read_text()
    return write(tmp_path, text)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        (
            'manway_center = ["10 in", "0 in"]',
            'manway_center = ["30 in", "0 in"]',
            "trays[0].manway_center",
        ),
        ('manway_length = "27.5 in"', 'manway_length = "-27.5 in"', "trays[0].manway_length"),
        ('manway_width = "15 in"', "manway_width = 0", "trays[0].manway_width"),
        ('tray_radius = "35 in"', 'tray_radius = "35 in"\ntray_colour = "blue"', "tray_colour"),
        ('manway_yaw = "90 deg"', 'manway_yaw = "90 deg"\nmanhole = 1', "trays[0].manhole"),
        ("friction = 0.4", "friction = -0.4", "friction"),
        ("n_trays = 3", "n_trays = 4", "n_trays"),
        (
            'robot_start = ["-22 in", "0 in", "0 deg"]',
            'robot_start = ["10 in", "0 in", "0 deg"]',
            "robot_start",
        ),
        ('tray_spacing = "22 in"', 'tray_spacing = "22 parsecs"', "tray_spacing"),
    ],
)
def test_bad_column_names_field_and_file(tmp_path, old, new, field):
    path = with_tray_line(old, new, tmp_path)
    with pytest.raises(ColumnConfigError) as error:
        load_column(path)
    assert str(path) in str(error.value)
    assert field in str(error.value)


def test_identical_stud_patterns_are_refused(tmp_path):
    text = DEFAULT_COLUMN_FILE.read_text()
    first = text.split("studs = ")[1].splitlines()[0]
    second = text.split("studs = ")[2].splitlines()[0]
    path = write(tmp_path, text.replace(second, first))
    with pytest.raises(ColumnConfigError, match=r"trays\[1\]\.studs"):
        load_column(path)


def test_missing_and_corrupt_files(tmp_path):
    with pytest.raises(ColumnConfigError, match="no such column file"):
        load_column(tmp_path / "nope.toml")
    with pytest.raises(ColumnConfigError, match="not valid TOML"):
        load_column(write(tmp_path, "tray_radius = = 3"))
    with pytest.raises(ColumnConfigError, match="trays"):
        load_column(write(tmp_path, 'tray_radius = "35 in"'))


def test_distance_outside_the_manway_is_signed_and_agrees_with_is_on_plate():
    column = default_column()
    manway = column.trays[0].manway
    center = column.manway_center_in_world(0)[:2]
    assert column.distance_outside_manway(0, center) == pytest.approx(-manway.width / 2)
    across = np.array([-math.sin(manway.yaw), math.cos(manway.yaw)])
    point = center + across * (manway.width / 2 + 0.07)
    assert column.distance_outside_manway(0, point) == pytest.approx(0.07)
    assert column.is_on_plate(0, point, margin=0.06)
    assert not column.is_on_plate(0, point, margin=0.08)
