"""``verify``: every library entry played in MuJoCo at every tray where it applies, judged.

An entry of kind ``transition_down`` or ``transition_up`` applies at every tray that has a
tray below it (down from tray i to i + 1, up from i + 1 to i, both through tray i's
manway); so does one of kind ``pre_motion`` or ``post_motion`` (the contact sequences
before and after a transition, written in the same manway frame, played on tray i or
i + 1). At each, the heading is chosen (:func:`choose_heading`), the entry is played by
the player's own controller, judged by :class:`VerifyCriteria` (pre- and post-motions on
their support margin and foot slip too), and the verdict recorded
through :mod:`library.verdicts`, bound to the file, the robot, the controller's
configuration and the geometry met. Progress goes to ``on_result``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import library
from library import verdicts
from library.index import resolve
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.behaviours import PlaybackConfig
from player.trials import play_transition
from player.verification.criteria import SUPPORT_KINDS, VerifyCriteria, judge
from player.verification.geometry import motion_geometry
from player.verification.heading import HeadingError, choose_heading

TRANSITION_KINDS = ("transition_down", "transition_up")
PLAYED_KINDS = TRANSITION_KINDS + SUPPORT_KINDS  # played through a tray's manway frame


def controller_hash(config: PlaybackConfig | None = None) -> str:
    """Hash of the playing controller's configuration (gains, settling time)."""
    return verdicts.config_hash(config or PlaybackConfig())


def expected_verdict(
    robot: RobotModel,
    column: ColumnGeometry,
    trajectory: library.Trajectory,
    path: Path,
    tray_index: int,
    turned: bool,
    config: PlaybackConfig | None = None,
) -> verdicts.Verdict:
    """The bindings a verdict for this play must carry (``passed`` False, nothing measured)."""
    return verdicts.Verdict(
        entry=trajectory.name,
        tray=tray_index,
        turned=turned,
        passed=False,
        failed=[],
        measured={},
        file_hash=verdicts.file_hash(path),
        robot_hash=robot.content_hash,
        controller_hash=controller_hash(config),
        geometry=motion_geometry(robot, column, trajectory, tray_index, turned).key(),
    )


@dataclass(frozen=True, slots=True)
class VerifyResult:
    """One row of the verification table."""

    verdict: verdicts.Verdict
    seconds: float  # [s] wall time of the play


def applicable_trays(trajectory: library.Trajectory, column: ColumnGeometry) -> list[int]:
    """The trays through whose manway ``trajectory`` is played (empty for other kinds)."""
    if trajectory.metadata.kind not in PLAYED_KINDS:
        return []
    return list(range(column.n_trays - 1))


def verify_library(
    robot: RobotModel,
    column: ColumnGeometry,
    directory: str | Path = library.DATA_DIR,
    only: list[str] | None = None,
    criteria: VerifyCriteria | None = None,
    config: PlaybackConfig | None = None,
    on_result: Callable[[VerifyResult], None] | None = None,
) -> list[VerifyResult]:
    """Verify the entries of ``directory`` (or those named in ``only``) on ``column``."""
    criteria, config = criteria or VerifyCriteria(), config or PlaybackConfig()
    names = list(only) if only else list(library.available(directory))
    results = []
    for name in names:
        path = resolve(name, directory)
        trajectory = library.load(name, column=column, directory=directory)
        for tray in applicable_trays(trajectory, column):
            start = time.perf_counter()
            try:
                turned = choose_heading(robot, column, trajectory, tray)
            except HeadingError as error:
                verdict = expected_verdict(robot, column, trajectory, path, tray, False, config)
                verdict = _with(verdict, False, [f"heading: {error}"], {})
            else:
                verdict = expected_verdict(robot, column, trajectory, path, tray, turned, config)
                outcome = play_transition(
                    robot, column, trajectory, tray, turned=turned, config=config
                )
                measured, failed = judge(outcome, criteria, trajectory.metadata.kind)
                verdict = _with(verdict, not failed, failed, measured)
            verdicts.record(verdict, directory)
            result = VerifyResult(verdict, time.perf_counter() - start)
            results.append(result)
            if on_result is not None:
                on_result(result)
    return results


def _with(
    verdict: verdicts.Verdict, passed: bool, failed: list[str], measured: dict[str, float]
) -> verdicts.Verdict:
    return replace(verdict, passed=passed, failed=failed, measured=measured)
