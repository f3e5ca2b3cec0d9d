"""The gate before a mission plays a library entry: only verified entries pass.

:func:`verified_entry` loads the entry, chooses its heading at the tray, and looks for a
passing verdict bound to this file, robot, controller configuration and geometry. Without
one it refuses (``library.verdicts.UnverifiedError`` naming the entry, the tray and the
failed criteria or "never verified", with the command to run), unless the caller allows
unverified entries for an experiment; the returned ``verified`` flag says which it was, so
the caller can log it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import library
from library import verdicts
from library.index import resolve
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.behaviours import PlaybackConfig
from player.verification.heading import choose_heading
from player.verification.verify import expected_verdict


@dataclass(frozen=True, slots=True)
class VerifiedEntry:
    """An entry cleared to play at one tray.

    Attributes:
        trajectory: the entry as loaded (manway frame).
        tray: the tray whose manway it passes.
        turned: its heading there.
        verified: a passing verdict exists (False only when unverified entries are allowed).
        reason: why it is unverified, if it is.
        file_hash: SHA-256 of the entry's file (the verdict is bound to it).
        controller_hash: hash of the playback configuration the verdict is bound to.
    """

    trajectory: library.Trajectory
    tray: int
    turned: bool
    verified: bool
    reason: str = ""
    file_hash: str = ""
    controller_hash: str = ""


def verified_entry(
    robot: RobotModel,
    column: ColumnGeometry,
    name: str,
    tray_index: int,
    directory: str | Path = library.DATA_DIR,
    allow_unverified: bool = False,
    config: PlaybackConfig | None = None,
) -> VerifiedEntry:
    """The entry ``name`` for tray ``tray_index``, if verified (or allowed unverified).

    Raises:
        library.LibraryError: the entry is missing or corrupt, or (``UnverifiedError``)
            has no passing verdict and unverified entries are not allowed.
        HeadingError: no heading puts the motion on solid plate at this tray.
    """
    config = config or PlaybackConfig()
    trajectory = library.load(name, column=column, directory=directory)
    turned = choose_heading(robot, column, trajectory, tray_index)
    wanted = expected_verdict(
        robot, column, trajectory, resolve(name, directory), tray_index, turned, config
    )
    hashes = {"file_hash": wanted.file_hash, "controller_hash": wanted.controller_hash}
    try:
        verdicts.require(wanted, directory)
    except verdicts.UnverifiedError as error:
        if not allow_unverified:
            raise
        return VerifiedEntry(trajectory, tray_index, turned, False, str(error), **hashes)
    return VerifiedEntry(trajectory, tray_index, turned, True, **hashes)
