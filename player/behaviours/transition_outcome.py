"""What a played transition did: where the robot ended, what touched the plates, and
whether it stood on its contacts (booked by
:class:`~player.behaviours.support_monitor.SupportMonitor`).

:class:`ContactMonitor` is fed every tick by a simulation harness with the (robot geom,
world geom) pairs in contact; it books each contact the plan does not schedule at that
time: a geom that makes no library contact, or a foot or wheel geom touching anything but
the tray it is planned on in a phase whose window (``allowance`` either side of its
touch-down and lift-off) holds the time.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

import library
from models.robot_model import base_roll_pitch
from player.verification.plan_contacts import NO_TRAY, PlanContacts

CONTACT_ALLOWANCE = 0.05  # [s] a scheduled contact geom may touch this early or late
_TRAY_OF_GEOM = re.compile(r"tray(\d+)_")


def tray_of_world_geom(name: str) -> int:
    """The tray a world geom belongs to (``tray1_plate2`` -> 1), or ``NO_TRAY``."""
    match = _TRAY_OF_GEOM.match(name)
    return int(match.group(1)) if match else NO_TRAY


@dataclass
class ContactMonitor:
    """Books unscheduled contacts of robot geoms with the world.

    Args:
        schedule: the trajectory's contact schedule.
        plan: the plan's contacts (the tray each contact is planned on, per phase).
        geoms_of_contact: library contact name -> the robot geoms that make it.
        start_time: [s] robot time at which the trajectory's first knot is played.
        trajectory_start: [s] the trajectory's own first time.
        allowance: [s] slack around scheduled touch-downs and lift-offs.

    Attributes:
        unscheduled: robot geom -> [s] total time it touched the world unplanned.
        first_unscheduled: robot geom -> (trajectory time [s], world geom) of the first.
    """

    schedule: library.ContactSchedule
    plan: PlanContacts
    geoms_of_contact: dict[str, tuple[str, ...]]
    start_time: float
    trajectory_start: float
    allowance: float = CONTACT_ALLOWANCE
    unscheduled: dict[str, float] = field(default_factory=dict)
    first_unscheduled: dict[str, tuple[float, str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        index = {name: c for c, name in enumerate(self.plan.names)}
        self._contact_of_geom = {
            g: index[c] for c, gs in self.geoms_of_contact.items() for g in gs if c in index
        }
        times = self.schedule.times()
        self._windows = times + np.array([-self.allowance, self.allowance])

    def planned(self, geom: str, world_geom: str, t: float) -> bool:
        """Whether ``geom`` may touch ``world_geom`` at trajectory time ``t`` [s]."""
        contact = self._contact_of_geom.get(geom)
        if contact is None:
            return False
        tray = tray_of_world_geom(world_geom)
        for p, (lo, hi) in enumerate(self._windows):
            if lo <= t <= hi and self.plan.phase_trays[p, contact] == tray != NO_TRAY:
                return True
        return False

    def add(self, time: float, contacts: list[tuple[str, str]], dt: float) -> None:
        """Book the (robot geom, world geom) ``contacts`` at robot ``time`` [s] for ``dt``."""
        # After the end the last knot is held: its phase's contacts stay scheduled.
        end = self._windows[-1, 1] - self.allowance if len(self._windows) else math.inf
        t = min(self.trajectory_start + time - self.start_time, end)
        booked = set()
        for geom, world_geom in contacts:
            if geom in booked or self.planned(geom, world_geom, t):
                continue
            booked.add(geom)
            self.unscheduled[geom] = self.unscheduled.get(geom, 0.0) + dt
            self.first_unscheduled.setdefault(geom, (t - self.trajectory_start, world_geom))


@dataclass(frozen=True, slots=True)
class TransitionOutcome:
    """What a played transition did.

    Attributes:
        final_q: (nq,) [m, -, rad] the state at the end, world frame.
        planned_final_q: (nq,) the trajectory's last knot, world frame.
        feet_heights: (4,) [m] world z of the foot spheres' lowest points at the end.
        contact_errors: library contact name -> [m] distance of its measured contact point
            from its planned plate at the end (height off the plate top; inf if off the
            plate's solid part), for the contacts the plan has active at its end.
        max_torque_ratio: [-] largest |demanded tau| / tau_max before clipping.
        time_over_torque_limit: [s] total time a demanded torque exceeded its limit.
        max_joint_error: [rad or m] largest |q_d - q| of an actuated joint.
        unscheduled_contacts: robot geom -> [s] time it touched the world unplanned.
        first_unscheduled: robot geom -> (trajectory time [s], world geom) of the first.
        fault: the error that stopped the playback, or ``""``.
        support_margin: [m] smallest signed distance of the CoM's x-y to the hull of the
            loaded contacts, over the support monitor's samples (negative outside,
            -inf with fewer than three non-collinear loaded contacts or when unmeasured).
        support_margin_time: [s] from the first knot, when it was sampled.
        support_margin_contacts: the number of loaded contacts then.
        foot_slip: support name (foot or wheel) -> [m] its largest horizontal travel in one
            stance.
        foot_slip_time: support name -> [s] from the first knot, when it was reached.
        contacts_sensed: whether the robot's contacts with the world were sensed (a
            simulator's contact list); ``False`` on a robot, where the unscheduled
            contacts, the support margin and the slip are not measured (and not judged).
    """

    final_q: np.ndarray
    planned_final_q: np.ndarray
    feet_heights: np.ndarray
    contact_errors: dict[str, float]
    max_torque_ratio: float
    time_over_torque_limit: float
    max_joint_error: float
    unscheduled_contacts: dict[str, float]
    first_unscheduled: dict[str, tuple[float, str]]
    fault: str = ""
    support_margin: float = -math.inf
    support_margin_time: float = math.nan
    support_margin_contacts: int = 0
    foot_slip: dict[str, float] = field(default_factory=dict)
    foot_slip_time: dict[str, float] = field(default_factory=dict)
    contacts_sensed: bool = True

    @property
    def base_error(self) -> float:
        """[m] final base position's distance from the plan's."""
        return float(np.linalg.norm(self.final_q[:3] - self.planned_final_q[:3]))

    @property
    def roll_pitch(self) -> tuple[float, float]:
        """[rad] final base roll and pitch (world frame, pinocchio's roll-pitch-yaw)."""
        return base_roll_pitch(self.final_q)

    @property
    def trunk_touched_plate(self) -> bool:
        """Whether a trunk geom touched a plate."""
        return any(name.startswith("trunk") for name in self.unscheduled_contacts)
