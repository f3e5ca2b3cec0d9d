r"""``GaitSequence``: the swing order of the quasi-static gait.

One leg swings at a time, the other three stay in contact (paper section III-B):

.. math::

    w_{FL} \to w_{BR} \to w_{FR} \to w_{BL} \to w_{FL} \to \cdots

In this project's naming (``models.robot_description.LEG_NAMES``) back right is ``RR`` and
back left is ``RL``, so the order is FL, RR, FR, RL.
"""

from __future__ import annotations

from models.robot_description import LEG_NAMES
from player.gait.exceptions import GaitError

SWING_ORDER: tuple[str, ...] = ("FL", "RR", "FR", "RL")
"""Legs in swing order (paper: FL, BR, FR, BL)."""


class GaitSequence:
    """Cycles through :data:`SWING_ORDER`.

    Attributes:
        phase: index into :data:`SWING_ORDER` of the next leg to swing.
    """

    def __init__(self, first_leg: str = "FL") -> None:
        if first_leg not in SWING_ORDER:
            raise GaitError(f"GaitSequence: unknown leg {first_leg!r} (legs: {SWING_ORDER})")
        self.phase = SWING_ORDER.index(first_leg)

    @property
    def next_leg(self) -> str:
        """Name of the leg that swings next."""
        return SWING_ORDER[self.phase]

    @property
    def next_leg_index(self) -> int:
        """Index of :attr:`next_leg` in the foot order ``LEG_NAMES`` (FL, FR, RL, RR)."""
        return LEG_NAMES.index(SWING_ORDER[self.phase])

    def leg_after(self, leg: str) -> str:
        """The leg that swings after ``leg``."""
        return SWING_ORDER[(SWING_ORDER.index(leg) + 1) % len(SWING_ORDER)]

    def advance(self) -> str:
        """Return the next leg and move the sequence on by one phase."""
        leg = SWING_ORDER[self.phase]
        self.phase = (self.phase + 1) % len(SWING_ORDER)
        return leg
