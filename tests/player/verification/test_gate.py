"""Only verified entries pass the gate: a verdict for this file, robot, controller, geometry."""

from __future__ import annotations

import dataclasses
import shutil
import tomllib

import pytest

import library
from library import verdicts
from models import RobotModel, default_column
from models.column import DEFAULT_COLUMN_FILE, column_from_dict
from player.verification.gate import verified_entry
from player.verification.verify import expected_verdict


@pytest.fixture()
def directory(tmp_path):
    shutil.copy(library.DATA_DIR / "down.npz", tmp_path / "down.npz")
    return tmp_path


def _pass(robot, column, directory, tray):
    trajectory = library.load("down", column=column, directory=directory)
    wanted = expected_verdict(robot, column, trajectory, directory / "down.npz", tray, tray == 1)
    verdicts.record(dataclasses.replace(wanted, passed=True), directory)


def test_never_verified_is_refused_unless_allowed(directory):
    robot, column = RobotModel(), default_column()
    with pytest.raises(verdicts.UnverifiedError, match="down at tray 0: never verified"):
        verified_entry(robot, column, "down", 0, directory)
    entry = verified_entry(robot, column, "down", 0, directory, allow_unverified=True)
    assert not entry.verified and "never verified" in entry.reason


def test_a_passing_verdict_lets_it_play_and_travels_to_nothing_else(directory):
    robot, column = RobotModel(), default_column()
    _pass(robot, column, directory, 0)
    entry = verified_entry(robot, column, "down", 0, directory)
    assert entry.verified and entry.turned is False
    # Tray 1 meets the same geometry, mirrored (the turned heading): the verdict holds.
    assert verified_entry(robot, column, "down", 1, directory).turned is True
    # Another friction is another geometry.
    raw = tomllib.loads(DEFAULT_COLUMN_FILE.read_text())
    raw["friction"] = 0.5
    slippery = column_from_dict(raw, "slippery")
    with pytest.raises(verdicts.UnverifiedError, match="never verified"):
        verified_entry(robot, slippery, "down", 0, directory)
    # A changed file is another file, even with the same motion.
    trajectory = library.load("down", directory=directory)
    metadata = dataclasses.replace(trajectory.metadata, notes=trajectory.metadata.notes + " x")
    library.save(dataclasses.replace(trajectory, metadata=metadata), directory)
    assert verdicts.file_hash(directory / "down.npz") != verdicts.read(directory)[0].file_hash
    with pytest.raises(verdicts.UnverifiedError, match="never verified"):
        verified_entry(robot, column, "down", 0, directory)


@pytest.mark.parametrize("name", library.available())
@pytest.mark.parametrize("tray", [0, 1])
def test_every_committed_entry_is_verified_as_committed(name, tray):
    """The committed library passes its own gate: each file, as it is now, has a passing
    verdict for this robot, this controller and the default column's geometry (a file or
    controller change without ``make library`` fails here)."""
    entry = verified_entry(RobotModel(), default_column(), name, tray)
    assert entry.verified and entry.turned == (tray == 1)
