"""Verdicts: recorded, read back, bound to file, robot, controller and geometry."""

from __future__ import annotations

import dataclasses
import math

import pytest

from library import LibraryError, verdicts


def _verdict(**changes) -> verdicts.Verdict:
    base = verdicts.Verdict(
        entry="down",
        tray=0,
        turned=False,
        passed=True,
        failed=[],
        measured={"base_from_plan": 0.033, "contact_on_plate": math.inf},
        file_hash="f" * 64,
        robot_hash="r" * 64,
        controller_hash="c" * 64,
        geometry={"tray_spacing": 0.5588, "lower_hole": [0.0, 0.508, 0.0]},
    )
    return dataclasses.replace(base, **changes)


def test_a_verdict_round_trips_and_a_newer_one_replaces_it(tmp_path):
    assert verdicts.read(tmp_path) == []
    verdicts.record(_verdict(), tmp_path)
    verdicts.record(_verdict(tray=1, turned=True), tmp_path)
    verdicts.record(_verdict(passed=False, failed=["tilt: 0.3 > 0.2"]), tmp_path)  # tray 0 again
    read = verdicts.read(tmp_path)
    assert [(v.tray, v.passed) for v in read] == [(0, False), (1, True)]
    assert read[0].measured["contact_on_plate"] == math.inf  # inf survives JSON


def test_a_rebuilt_file_drops_the_verdicts_of_the_one_it_replaced(tmp_path):
    verdicts.record(_verdict(), tmp_path)
    verdicts.record(_verdict(tray=1, turned=True), tmp_path)
    verdicts.record(_verdict(entry="up"), tmp_path)
    verdicts.record(_verdict(file_hash="g" * 64), tmp_path)  # down rebuilt, tray 0 verified
    read = verdicts.read(tmp_path)
    assert [(v.entry, v.tray, v.file_hash[0]) for v in read] == [("down", 0, "g"), ("up", 0, "f")]


def test_require_finds_only_a_passing_verdict_with_the_same_bindings(tmp_path):
    verdicts.record(_verdict(), tmp_path)
    assert verdicts.require(_verdict(passed=False, measured={}), tmp_path).passed
    for field, other in (
        ("file_hash", "g" * 64),
        ("robot_hash", "s" * 64),
        ("controller_hash", "d" * 64),
        ("geometry", {"tray_spacing": 0.6, "lower_hole": [0.0, 0.508, 0.0]}),
    ):
        with pytest.raises(verdicts.UnverifiedError, match="down at tray 0: never verified"):
            verdicts.require(_verdict(**{field: other}), tmp_path)


def test_a_failed_verdict_is_named_with_its_criteria_and_the_command(tmp_path):
    verdicts.record(_verdict(passed=False, failed=["tilt: 0.3 > 0.2"]), tmp_path)
    with pytest.raises(verdicts.UnverifiedError) as caught:
        verdicts.require(_verdict(), tmp_path)
    message = str(caught.value)
    assert "down at tray 0: failed verification (tilt: 0.3 > 0.2)" in message
    assert f"python -m player verify --library {tmp_path} --only down" in message
    assert "--allow-unverified" in message


def test_a_corrupt_verdicts_file_is_refused_by_name(tmp_path):
    (tmp_path / verdicts.VERDICTS_FILE).write_text('{"not": "a list"')
    with pytest.raises(LibraryError, match="verdicts.json: not a verdicts file"):
        verdicts.read(tmp_path)


def test_geometry_keys_round_so_the_same_place_compares_equal():
    a = verdicts.MotionGeometry(
        0.5588, 0.00635, 0.6985, 0.381, 0.4, (1e-12, 0.508, -1e-13), None, (0.0, 0.254, 0.889)
    )
    b = dataclasses.replace(a, lower_hole=(0.0, 0.50800001, 0.0))
    assert a.key() == b.key()
    assert a.key() != dataclasses.replace(a, friction=0.41).key()
