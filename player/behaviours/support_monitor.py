"""``SupportMonitor``: whether the robot stood on its contacts while a motion played.

A simulation harness feeds it the simulator's :class:`~player.messages.SupportContacts`
every ``period`` (robot time; 10 ms, a decimation of the 1 ms control tick). At each
sample it measures, from physics and never from the plan:

- the **support margin**: the signed distance of the CoM's x-y to the convex hull (x-y)
  of the contacts between the robot and the world that carry more than ``min_force``
  (:func:`~player.verification.support_polygon.support_margin`: negative outside,
  ``-inf`` with fewer than three non-collinear loaded points); the motion's is the
  smallest over its samples;
- the **slip** of each support (the four feet and the wheel): while it carries load at
  consecutive samples it is in stance; ``settle`` after the sample that found it loaded,
  its geom centre's x-y is taken as the stance's anchor, and its slip is the largest
  horizontal distance from that anchor until the stance ends. The motion's slip of a
  support is the largest over its stances. A foot that lifts off and touches down
  between two samples (under 10 ms of flight) counts as one stance.

Sampling starts ``settle`` after ``start_time`` (the robot time of the trajectory's first
knot; a robot placed by the simulator carries no load before its first physics step), and
times are reported from ``start_time``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from player.messages import SupportContacts
from player.verification.support_polygon import support_margin

SUPPORT_PERIOD = 0.01  # [s] robot time between samples
SETTLE_TIME = 0.02  # [s] after a touch-down before the stance's position is taken
LOADED_FORCE = 1.0  # [N] a contact with a larger normal force carries load


@dataclass
class SupportMonitor:
    """Books the support margin and the supports' slip over a played motion.

    Args:
        supports: the support names, in the order of the samples' supports.
        start_time: [s] robot time at which the motion's first knot is played.
        period: [s] robot time between samples.
        settle: [s] a stance's first moments not judged for slip.
        min_force: [N] the normal force above which a contact carries load.

    Attributes:
        margin: [m] smallest support margin sampled (-inf before the first: unmeasured).
        margin_time: [s] from ``start_time``, when it was sampled.
        margin_contacts: the number of loaded contacts then.
        slip: support name -> [m] its largest slip in one stance (supports that had a
            judged stance only).
        slip_time: support name -> [s] from ``start_time``, when that slip was reached.
        samples: how many samples were booked.
    """

    supports: tuple[str, ...]
    start_time: float
    period: float = SUPPORT_PERIOD
    settle: float = SETTLE_TIME
    min_force: float = LOADED_FORCE
    margin: float = -math.inf
    margin_time: float = math.nan
    margin_contacts: int = 0
    slip: dict[str, float] = field(default_factory=dict)
    slip_time: dict[str, float] = field(default_factory=dict)
    samples: int = 0

    def __post_init__(self) -> None:
        n = len(self.supports)
        self._next = -math.inf
        # Per support, Python floats (five of them: numpy's per-call cost would dominate):
        # robot time [s] of the stance's first sample and its x-y [m] after settling.
        self._touched: list[float | None] = [None] * n
        self._anchor: list[tuple[float, float] | None] = [None] * n

    def due(self, time: float) -> bool:
        """Whether a sample is due at robot ``time`` [s] (the harness then calls ``add``).

        None is in the first ``settle`` after ``start_time``: a robot placed by the
        simulator touches its plates without load until the first physics step.
        """
        return time >= self._next and time - self.start_time >= self.settle - 1e-9

    def add(self, time: float, contacts: SupportContacts) -> None:
        """Book the sample ``contacts`` taken at robot ``time`` [s]."""
        self._next = time + self.period - 1e-9  # float rounding of the tick times
        since = time - self.start_time
        loaded = contacts.normal_forces > self.min_force
        margin = support_margin(contacts.com_in_world, contacts.points_in_world[loaded])
        if margin < self.margin or not self.samples:
            self.margin, self.margin_time = margin, since
            self.margin_contacts = int(np.count_nonzero(loaded))
        self.samples += 1
        in_stance = set(contacts.support_of_contact[loaded].tolist())
        positions = contacts.support_positions_in_world
        for s, name in enumerate(self.supports):
            if s not in in_stance:
                self._touched[s] = self._anchor[s] = None
                continue
            touched = self._touched[s]
            if touched is None:
                self._touched[s] = touched = time
            if time - touched < self.settle - 1e-9:
                continue
            x, y = float(positions[s, 0]), float(positions[s, 1])
            anchor = self._anchor[s]
            if anchor is None:
                self._anchor[s] = anchor = (x, y)
            slip = math.hypot(x - anchor[0], y - anchor[1])
            if slip > self.slip.get(name, -1.0):
                self.slip[name], self.slip_time[name] = slip, since
