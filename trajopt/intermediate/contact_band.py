"""Where each limb last stood and next stands, and the contact schedule's touch band.

A limb on the ground is in contact; a limb in the air within ``band`` of the point it
just left or is about to land on is *scheduled* in contact too: the player's tracking
puts a wheel or foot a few millimetres off its planned height (4 mm measured for the
wheel after *up*, the body pitched 1 deg), and a touch a few millimetres early would
otherwise be an unplanned contact. The statics give such a limb no load.
"""

from __future__ import annotations

import numpy as np

from models import RobotModel
from trajopt.intermediate.limb_places import limb_points
from trajopt.intermediate.sequence_problem import LIMBS

TOUCH_BAND = 0.005  # [m]


def stand_points(
    robot: RobotModel, q: np.ndarray, grounded: list[frozenset[str]]
) -> tuple[np.ndarray, list[list[np.ndarray | None]], list[list[np.ndarray | None]]]:
    """(points (N, 5, 3) [m], before, after): each sample's limb contact points, and per
    sample and limb the point it last stood on and the one it next stands on (None: none)."""
    points = np.array([limb_points(robot, qk) for qk in q])
    before: list[list[np.ndarray | None]] = []
    last: list[np.ndarray | None] = [None] * len(LIMBS)
    for k in range(len(q)):
        last = [points[k, i] if limb in grounded[k] else last[i] for i, limb in enumerate(LIMBS)]
        before.append(list(last))
    after: list[list[np.ndarray | None]] = [[] for _ in range(len(q))]
    upcoming: list[np.ndarray | None] = [None] * len(LIMBS)
    for k in reversed(range(len(q))):
        upcoming = [
            points[k, i] if limb in grounded[k] else upcoming[i] for i, limb in enumerate(LIMBS)
        ]
        after[k] = list(upcoming)
    return points, before, after


def near_stand(
    points: np.ndarray,
    before: list[list[np.ndarray | None]],
    after: list[list[np.ndarray | None]],
    k: int,
    i: int,
    distance: float,
) -> bool:
    """Limb ``i`` at sample ``k`` is within ``distance`` [m] of where it last stood or next
    stands."""
    gaps = [np.linalg.norm(points[k, i] - p) for p in (before[k][i], after[k][i]) if p is not None]
    return min(gaps, default=np.inf) <= distance


def scheduled_contacts(
    robot: RobotModel, q: np.ndarray, grounded: list[frozenset[str]], band: float = TOUCH_BAND
) -> list[frozenset[str]]:
    """Per sample, the limbs scheduled in contact: on the ground, or within ``band`` [m] of
    the point they left or land on."""
    points, before, after = stand_points(robot, q, grounded)
    return [
        frozenset(
            limb
            for i, limb in enumerate(LIMBS)
            if limb in grounded[k] or near_stand(points, before, after, k, i, band)
        )
        for k in range(len(q))
    ]
