"""``PlanContacts``: where a planned motion puts its contacts, and on which tray.

For each knot of a trajectory in the world frame: the position of each library contact
(:mod:`models.contact_points`: the lowest point of a foot sphere or of the wheel) and the
tray whose plate
top it rests at (the nearest plate height within ``PLATE_TOLERANCE``), and which contacts
the schedule has active. Per phase and contact, the tray it is planned on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import library
from models.column import ColumnGeometry
from models.contact_points import contact_points_in_world
from models.robot_model import RobotModel

PLATE_TOLERANCE = 0.01  # [m] a contact point this close to a plate's top height is on it
NO_TRAY = -1


@dataclass(frozen=True, slots=True)
class PlanContacts:
    """The contacts of a planned motion.

    Attributes:
        names: the contact names, ``library.CONTACT_NAMES`` order.
        positions: (K, C, 3) [m] world position of each contact point at each knot.
        active: (K, C) bool, scheduled active in a phase containing the knot.
        trays: (K, C) int, the tray whose plate top the point is at, or ``NO_TRAY``.
        phase_trays: (P, C) int, the tray each active contact is planned on in each phase
            (``NO_TRAY`` where it is not active).
    """

    names: tuple[str, ...]
    positions: np.ndarray
    active: np.ndarray
    trays: np.ndarray
    phase_trays: np.ndarray


def plan_contacts(
    robot: RobotModel, column: ColumnGeometry, trajectory: library.Trajectory
) -> PlanContacts:
    """The contacts of ``trajectory`` (world frame, e.g. from ``library.trajectory_in_world``)."""
    names = library.CONTACT_NAMES
    data = robot.model.createData()
    heights = np.array([tray.height for tray in column.trays])
    n = trajectory.t.size
    positions = np.array(
        [contact_points_in_world(robot, trajectory.q[k], names, data) for k in range(n)]
    )
    gaps = np.abs(positions[:, :, 2, None] - heights[None, None, :])
    trays = np.where(gaps.min(axis=2) <= PLATE_TOLERANCE, gaps.argmin(axis=2), NO_TRAY)
    schedule = trajectory.schedule
    mask = schedule.active_mask(names)
    times = schedule.times()
    active = np.zeros((n, len(names)), dtype=bool)
    phase_trays = np.full(mask.shape, NO_TRAY)
    for p, (start, end) in enumerate(times):
        inside = (trajectory.t >= start - 1e-9) & (trajectory.t <= end + 1e-9)
        active[inside] |= mask[p]
        for c in np.flatnonzero(mask[p]):
            on = trays[inside, c]
            on = on[on != NO_TRAY]
            if on.size:
                phase_trays[p, c] = int(np.bincount(on).argmax())
    return PlanContacts(names, positions, active, trays, phase_trays)
