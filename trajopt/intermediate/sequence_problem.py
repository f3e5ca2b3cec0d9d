"""``SequenceProblem``: what the contact-sequence MIQP of an intermediate motion is given.

All positions are x-y in the manway frame [m] (the frame library entries are written
in); yaw is about its z axis [rad]. The five limbs are, in the paper's order,
:data:`LIMBS` = (wheel, FL, FR, RL, RR). Each limb has two places: where it is at the
start and where it must be at the end (the neighbouring entry's knot); the sequence
decides when each goes from one to the other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LIMBS: tuple[str, ...] = ("wheel", "FL", "FR", "RL", "RR")
# the paper's integer domains: c in {0, 2} for wheel, RL, RR and {0, 1} for FL, FR, so
# that the c of one step summing to 2 moves the wheel, one rear leg or both front legs
LIMB_WEIGHTS: tuple[int, ...] = (2, 1, 1, 2, 2)


@dataclass(frozen=True, slots=True)
class SequenceProblem:
    """One intermediate motion's contact-sequence problem.

    Attributes:
        name: the entry it is for (``"pre_down"`` ...), used in messages.
        base_start: [m, m, rad] (3,) base x, y, yaw at the start.
        base_target: [m, m, rad] (3,) base x, y, yaw at the end.
        limb_start: [m] (5, 2) each limb's contact point (foot sphere centre, wheel
            contact point) at the start, manway frame.
        limb_target: [m] (5, 2) the same at the end.
        start_on_plate: (5,) the limb rests on a plate at its start place.
        target_on_plate: (5,) the limb rests on a plate at its target place.
        anchor_in_base: [m] (5, 2) each limb's anchor (the hip's nominal foothold, the arm
            mount) in the base frame; the reach box is about it.
        reach_low: [m] (5, 2) lower corner of the box, base frame relative to the anchor,
            that the limb's contact point must stay in at every step it is on the ground
            (and at the step it lifts and is placed).
        reach_high: [m] (5, 2) upper corner of that box.
        com_in_base_start: [m] (2,) the centre of mass in the base frame (x-y), all
            limbs at their start joints.
        com_shift_in_base: [m] (5, 2) how the base-frame centre of mass moves when limb
            ``i`` alone goes from its start joints to its target joints.
    """

    name: str
    base_start: np.ndarray
    base_target: np.ndarray
    limb_start: np.ndarray
    limb_target: np.ndarray
    start_on_plate: np.ndarray
    target_on_plate: np.ndarray
    anchor_in_base: np.ndarray
    reach_low: np.ndarray
    reach_high: np.ndarray
    com_in_base_start: np.ndarray
    com_shift_in_base: np.ndarray

    def already_there(self, tolerance: float = 1e-3) -> np.ndarray:
        """(5,) the limbs whose start place is their target place (within ``tolerance`` [m])."""
        return np.linalg.norm(self.limb_target - self.limb_start, axis=1) <= tolerance
