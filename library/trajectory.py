"""``Trajectory``: the time series of one optimised motion, with its contact schedule.

Conventions (pinocchio's, as in :mod:`models.robot_model`): ``q = [p_base (3) [m],
quat_base xyzw (4), joints (nj) [rad or m]]``, ``v = [v_base_in_base (3) [m/s],
omega_base_in_base (3) [rad/s], joint rates (nj)]``. Library trajectories are in the frame
of the manway they pass through (``frame == "manway"``): the base pose and the contact
forces are expressed in it; :func:`library.frames.trajectory_in_world` maps them to a
given manway of a column.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from library.metadata import TrajectoryMetadata
from models.robot_description import FOOT_FRAMES, WHEEL_CONTACT_FRAME

CONTACT_NAMES: tuple[str, ...] = (*FOOT_FRAMES, WHEEL_CONTACT_FRAME)
MANWAY_FRAME = "manway"


@dataclass(frozen=True, slots=True)
class ContactPhase:
    """One phase of a fixed contact schedule.

    Attributes:
        start: [s] phase start time.
        end: [s] phase end time.
        active: the contacts that touch during the phase, a subset of :data:`CONTACT_NAMES`.
    """

    start: float
    end: float
    active: frozenset[str]


@dataclass(frozen=True, slots=True)
class ContactSchedule:
    """Contiguous contact phases covering the trajectory's time grid.

    Attributes:
        phases: the phases, in time order; each starts where the previous one ends.
    """

    phases: tuple[ContactPhase, ...]

    def times(self) -> np.ndarray:
        """Start and end times (P, 2) [s] of the phases."""
        return np.array([(p.start, p.end) for p in self.phases], dtype=float).reshape(-1, 2)

    def active_mask(self, names: tuple[str, ...] = CONTACT_NAMES) -> np.ndarray:
        """Which contacts are active (P, len(names)) bool, columns in ``names`` order."""
        mask = np.zeros((len(self.phases), len(names)), dtype=bool)
        for row, phase in enumerate(self.phases):
            mask[row] = [n in phase.active for n in names]
        return mask

    @classmethod
    def from_arrays(
        cls, times: np.ndarray, mask: np.ndarray, names: tuple[str, ...] = CONTACT_NAMES
    ) -> ContactSchedule:
        """Inverse of :meth:`times` and :meth:`active_mask`."""
        return cls(
            phases=tuple(
                ContactPhase(
                    start=float(start),
                    end=float(end),
                    active=frozenset(n for n, on in zip(names, row, strict=True) if on),
                )
                for (start, end), row in zip(times, mask, strict=True)
            )
        )


@dataclass(frozen=True, slots=True, eq=False)
class Trajectory:
    """One optimised motion: knots of q, v, tau and contact forces on a time grid.

    Arrays are compared field by field (there is no ``==``); those of a loaded trajectory
    are read-only.

    Attributes:
        metadata: name, kind, provenance, solver report, robot hash and column geometry.
        t: time grid (N,) [s], strictly increasing.
        q: configurations (N, nq) at the knots.
        v: velocities (N, nv) at the knots.
        tau: actuator torques (N, n_act) [N m or N], ``RobotModel.actuated_joint_names`` order.
        contact_forces: (N, n_contacts, 3) [N] force on the robot at each contact of
            :data:`CONTACT_NAMES`, axes of ``frame``; zero when inactive.
        schedule: the contact phases.
        frame: ``"manway"`` for library trajectories; ``"world:tray<i>"`` after
            :func:`library.frames.trajectory_in_world`.
    """

    metadata: TrajectoryMetadata
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    contact_forces: np.ndarray
    schedule: ContactSchedule
    frame: str = field(default=MANWAY_FRAME)

    @property
    def name(self) -> str:
        """The library name."""
        return self.metadata.name

    @property
    def n_knots(self) -> int:
        """Number of knots N."""
        return int(self.t.shape[0])

    @property
    def start_time(self) -> float:
        """[s] first time of the grid."""
        return float(self.t[0])

    @property
    def end_time(self) -> float:
        """[s] last time of the grid."""
        return float(self.t[-1])

    @property
    def duration(self) -> float:
        """[s] end time minus start time."""
        return self.end_time - self.start_time

    def arrays(self) -> dict[str, np.ndarray]:
        """The knot arrays by name (t, q, v, tau, contact_forces), as stored in the file."""
        return {
            "t": self.t,
            "q": self.q,
            "v": self.v,
            "tau": self.tau,
            "contact_forces": self.contact_forces,
        }
