"""The start offsets the slow start-tolerance tests play: every corner of
:class:`~player.behaviours.StartTolerance`'s box, (forward [m], left [m], yaw [rad]) in
the frame of the motion's heading at its first knot, where the offsets add up."""

from __future__ import annotations

import itertools

import numpy as np

from models import RobotModel, default_column
from player.behaviours import PlaybackConfig
from player.trials import play_transition
from player.verification.criteria import VerifyCriteria, judge

BOX = PlaybackConfig().start_tolerance
CORNERS = tuple(
    (f * BOX.forward, s * BOX.left, y * BOX.yaw)
    for f, s, y in itertools.product((1.0, -1.0), repeat=3)
)


def corner_id(offset: tuple[float, float, float]) -> str:
    return f"{offset[0] * 100:+.0f}cm,{offset[1] * 100:+.0f}cm,{np.rad2deg(offset[2]):+.0f}deg"


def play_corners(name: str) -> dict:
    """{offset: (measured, failed)} of ``name`` played through tray 0 from each corner,
    judged by ``verify``'s criteria."""
    robot, column = RobotModel(), default_column()
    criteria = VerifyCriteria()
    return {
        offset: judge(play_transition(robot, column, name, 0, start_offset=offset), criteria)
        for offset in CORNERS
    }
