"""The default inspection route on a tray: waypoints around the manway, ending at the
approach point in front of it (world x-y [m])."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.column import ColumnGeometry


@dataclass(frozen=True, slots=True)
class RouteConfig:
    """The route's offsets in the manway frame: u along its long side, w across it (w
    pointing away from the tray centre), both from the manway centre [m]."""

    inspect_across: float = 0.554  # [m] -w of the inspection waypoints on the near side
    inspect_along: tuple[float, float] = (0.35, 0.45)  # [m] u of those waypoints
    corner_along: float = 0.55  # [m] u of the waypoint at the manway's far corner
    corner_across: float = 0.32  # [m] -w of it: outside the filter's grown ellipse
    back_across: float = 0.604  # [m] -w of the waypoint on the way back
    back_along: float = -0.30  # [m] u of that waypoint
    approach_across: float = 0.55  # [m] -w of the approach point, facing the long side


def default_route(
    column: ColumnGeometry, tray_index: int = 0, config: RouteConfig = RouteConfig()
) -> list[np.ndarray]:
    """Waypoints of the default inspection: beside the manway's long side, to its far
    corner, back, and round to the approach point.

    The route is written in the manway's frame so it follows the manway wherever it is
    placed. The last point is the approach point, ``approach_across`` behind the manway
    centre on the tray-centre side, where the robot faces the hole.
    """
    manway = column.trays[tray_index].manway
    hole = np.asarray(column.center) + np.asarray(manway.center_in_tray)
    u = np.array([math.cos(manway.yaw), math.sin(manway.yaw)])
    w = np.array([-u[1], u[0]])
    if w @ np.asarray(manway.center_in_tray) < 0.0:
        w = -w
    first, second = config.inspect_along
    return [
        hole - w * config.inspect_across + u * first,
        hole - w * config.corner_across + u * config.corner_along,
        hole - w * config.inspect_across + u * second,  # back the way it came
        hole - w * config.back_across + u * config.back_along,
        hole - w * config.approach_across,
    ]
