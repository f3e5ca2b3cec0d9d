"""Where the mission stands to look: points on a line out of the manway, pulled in until
they lie inside the walker's safe set (the filter's barriers, with a little room)."""

from __future__ import annotations

import math

import numpy as np

from models.column import ColumnGeometry
from player.mission.mission_file import work_frame_to_world, work_frame_yaw
from player.safety import SafetyFilter

ROOM = 0.01  # [-, m^2] h1 and h2 of the filter at a chosen point, at least
SCALES = (1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.65, 0.6)  # of the distance, tried in turn


def back_off(
    barriers: SafetyFilter, point: np.ndarray, direction: np.ndarray, distance: float
) -> np.ndarray | None:
    """[m] (2,) ``point + s distance direction`` for the largest ``s`` in :data:`SCALES`
    that lies in the filter's safe set with :data:`ROOM`; None if none does."""
    for scale in SCALES:
        candidate = np.asarray(point, dtype=float) + scale * distance * np.asarray(direction)
        h1 = barriers.manway.value(candidate) if barriers.manway is not None else math.inf
        h2 = barriers.rim.value(candidate) if barriers.rim is not None else math.inf
        if min(h1, h2) >= ROOM:
            return candidate
    return None


def search_pose(
    column: ColumnGeometry, tray: int, distance: float, barriers: SafetyFilter
) -> tuple[np.ndarray, float]:
    """[m] (2,) and [rad]: where the robot looks for tray ``tray``'s manway, facing it,
    ``distance`` in front of its centre (the work frame's x axis), or nearer where the safe
    set ends first.

    Raises:
        ValueError: not even 60 % of the distance is in the safe set.
    """
    origin = work_frame_to_world(column, tray, np.zeros(2))
    axis = work_frame_to_world(column, tray, np.array([1.0, 0.0])) - origin
    point = back_off(barriers, origin, axis, distance)
    if point is None:
        raise ValueError(
            f"tray {tray}: no search pose within {distance:.2f} m in front of the manway lies "
            "in the walker's safe set (the hole is too near the rim on that side)"
        )
    return point, math.remainder(work_frame_yaw(column, tray) + math.pi, math.tau)
