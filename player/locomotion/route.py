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

    side_clearance: float = 0.22  # [m] beyond the short side, for the waypoint beside it
    inspect_across: float = 0.554  # [m] -w of the inspection waypoints on the near side
    inspect_along: tuple[float, float] = (0.35, 0.50)  # [m] u of those waypoints
    back_across: float = 0.604  # [m] -w of the waypoint on the way back
    back_along: float = -0.30  # [m] u of that waypoint
    approach_across: float = 0.55  # [m] -w of the approach point, facing the long side


def default_route(
    column: ColumnGeometry, tray_index: int = 0, config: RouteConfig = RouteConfig()
) -> list[np.ndarray]:
    """Waypoints of the default inspection: beside the manway's long side, past its short
    side, back, and round to the approach point.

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
    along = manway.length / 2 + config.side_clearance
    first, second = config.inspect_along
    return [
        hole - w * config.inspect_across + u * first,
        hole + u * along,
        hole - w * config.inspect_across + u * second,  # back the way it came, not past the corner
        hole - w * config.back_across + u * config.back_along,
        hole - w * config.approach_across,
    ]
