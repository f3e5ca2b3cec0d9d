"""What a played transition did: where the robot ended and what touched the plates.

:class:`ContactMonitor` is fed every tick by a simulation harness with the names of the
robot geoms touching the world; it books each contact that the trajectory's schedule does
not plan at that time (a foot or the wheel is planned while its contact is active, with
``allowance`` either side of each touch-down and lift-off).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import library
from models.robot_model import base_roll_pitch

CONTACT_ALLOWANCE = 0.05  # [s] a scheduled contact geom may touch this early or late


@dataclass
class ContactMonitor:
    """Books unscheduled contacts of robot geoms with the world.

    Args:
        schedule: the trajectory's contact schedule.
        geoms_of_contact: library contact name -> the robot geoms that make it.
        start_time: [s] robot time at which the trajectory's first knot is played.
        trajectory_start: [s] the trajectory's own first time.
        allowance: [s] slack around scheduled touch-downs and lift-offs.

    Attributes:
        unscheduled: geom name -> [s] total time it touched the world unplanned.
        first_unscheduled: geom name -> [s] trajectory time of its first such contact.
    """

    schedule: library.ContactSchedule
    geoms_of_contact: dict[str, tuple[str, ...]]
    start_time: float
    trajectory_start: float
    allowance: float = CONTACT_ALLOWANCE
    unscheduled: dict[str, float] = field(default_factory=dict)
    first_unscheduled: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._contact_of_geom = {g: c for c, gs in self.geoms_of_contact.items() for g in gs}
        # Per contact, the [start, end] intervals it is scheduled, widened by the allowance.
        self._windows: dict[str, list[tuple[float, float]]] = {}
        for phase in self.schedule.phases:
            for name in phase.active:
                self._windows.setdefault(name, []).append(
                    (phase.start - self.allowance, phase.end + self.allowance)
                )

    def planned(self, geom: str, t: float) -> bool:
        """Whether ``geom`` may touch the world at trajectory time ``t`` [s]."""
        contact = self._contact_of_geom.get(geom)
        if contact is None:
            return False
        return any(lo <= t <= hi for lo, hi in self._windows.get(contact, ()))

    def add(self, time: float, touching: list[str], dt: float) -> None:
        """Book the geoms ``touching`` the world at robot ``time`` [s] for one period ``dt``."""
        t = min(
            self.trajectory_start + time - self.start_time,
            self.schedule.phases[-1].end if self.schedule.phases else np.inf,
        )
        for geom in touching:
            if not self.planned(geom, t):
                self.unscheduled[geom] = self.unscheduled.get(geom, 0.0) + dt
                self.first_unscheduled.setdefault(geom, t - self.trajectory_start)


@dataclass(frozen=True, slots=True)
class TransitionOutcome:
    """What a played transition did.

    Attributes:
        final_q: (nq,) [m, -, rad] the state at the end, world frame.
        planned_final_q: (nq,) the trajectory's last knot, world frame.
        feet_heights: (4,) [m] world z of the foot spheres' lowest points at the end.
        max_torque_ratio: [-] largest |demanded tau| / tau_max before clipping.
        time_over_torque_limit: [s] total time a demanded torque exceeded its limit.
        max_joint_error: [rad or m] largest |q_d - q| of an actuated joint.
        unscheduled_contacts: geom -> [s] time it touched a plate without being planned.
        fault: the error that stopped the playback, or ``""``.
    """

    final_q: np.ndarray
    planned_final_q: np.ndarray
    feet_heights: np.ndarray
    max_torque_ratio: float
    time_over_torque_limit: float
    max_joint_error: float
    unscheduled_contacts: dict[str, float]
    fault: str = ""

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
