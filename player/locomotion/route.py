"""The default inspection route on a tray: waypoints around the manway, then the
transition-ready spot in front of it (world x-y [m])."""

from __future__ import annotations

import math

import numpy as np

from models.column import ColumnGeometry

TRANSITION_READY_STANDOFF = 0.55  # [m] base centre to manway centre, facing the long side


def default_route(column: ColumnGeometry, tray_index: int = 0) -> list[np.ndarray]:
    """Waypoints of the default inspection: beside the manway's long side, back, and round.

    The route is written in the manway's frame (u along its long side, w across it, w
    pointing away from the tray centre) so it follows the manway wherever it is placed.
    The last point is the transition-ready spot, ``TRANSITION_READY_STANDOFF`` behind the
    manway centre on the tray-centre side, where the robot faces the hole.
    """
    manway = column.trays[tray_index].manway
    hole = np.asarray(column.center) + np.asarray(manway.center_in_tray)
    u = np.array([math.cos(manway.yaw), math.sin(manway.yaw)])
    w = np.array([-u[1], u[0]])
    if w @ np.asarray(manway.center_in_tray) < 0.0:
        w = -w
    along = manway.length / 2 + 0.22  # [m] clear of the manway's short side
    return [
        hole - w * 0.554 + u * 0.35,
        hole + u * along,
        hole - w * 0.554 + u * 0.50,  # back the way it came: no diagonal past the corner
        hole - w * 0.604 - u * 0.30,
        hole - w * TRANSITION_READY_STANDOFF,
    ]
