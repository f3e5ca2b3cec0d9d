"""Which way round a transition goes through a manway.

The hole is symmetric, so a motion written in the manway frame fits it from either long
side (the frame turned by pi about z). The manways of a column alternate sides, so the
heading that suits one tray can land the robot in the next tray's hole. A heading is
usable when every contact the plan has active, at every knot, rests on solid plate at
least ``clearance`` from any hole and rim; :func:`choose_heading` takes the manway frame
if it is usable, else the turned one, else refuses.
"""

from __future__ import annotations

import library
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.exceptions import PlayerError
from player.verification.plan_contacts import NO_TRAY, plan_contacts

FOOTHOLD_CLEARANCE = 0.02  # [m] planned contacts this far inside solid plate (plans keep 3 cm)


class HeadingError(PlayerError):
    """Neither heading puts the motion's contacts on solid plate."""


def heading_problems(
    robot: RobotModel,
    column: ColumnGeometry,
    trajectory: library.Trajectory,
    tray_index: int,
    turned: bool,
    clearance: float = FOOTHOLD_CLEARANCE,
) -> list[str]:
    """What is wrong with one heading (empty when usable), one line per contact."""
    world = library.trajectory_in_world(trajectory, column, tray_index, turned)
    contacts = plan_contacts(robot, column, world)
    problems: dict[str, str] = {}
    for k in range(world.t.size):
        for c, name in enumerate(contacts.names):
            if not contacts.active[k, c] or name in problems:
                continue
            tray = int(contacts.trays[k, c])
            xy = contacts.positions[k, c, :2]
            if tray == NO_TRAY:
                problems[name] = f"{name} at t = {world.t[k]:.2f} s is on no plate"
            elif not column.is_on_plate(tray, xy, margin=clearance):
                problems[name] = (
                    f"{name} at t = {world.t[k]:.2f} s is within {100 * clearance:.0f} cm of "
                    f"a hole or the rim of tray {tray}"
                )
    return list(problems.values())


def choose_heading(
    robot: RobotModel, column: ColumnGeometry, trajectory: library.Trajectory, tray_index: int
) -> bool:
    """``turned`` for ``trajectory`` at ``tray_index``: False (manway frame) if usable.

    Raises:
        HeadingError: neither heading is usable; the message says why for each.
    """
    reasons = {}
    for turned in (False, True):
        problems = heading_problems(robot, column, trajectory, tray_index, turned)
        if not problems:
            return turned
        reasons["turned" if turned else "manway frame"] = problems[0]
    raise HeadingError(
        f"{trajectory.name} at tray {tray_index} of {column.source}: no heading puts the "
        "contacts on solid plate ("
        + "; ".join(f"{heading}: {why}" for heading, why in reasons.items())
        + "); move the manways or make an entry for this column (make library COLUMN=...)"
    )
