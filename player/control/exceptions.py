"""Exceptions raised by ``player.control``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from player.exceptions import PlayerError

if TYPE_CHECKING:
    from player.control.inverse_dynamics_qp import InverseDynamicsProblem


class ControlError(PlayerError):
    """Base class of the errors of the whole-body and transition controllers."""


class InvalidReferenceError(ControlError):
    """A reference (base pose, foot targets, stance set) is malformed; the message names it."""


class InfeasibleQPError(ControlError):
    """The inverse-dynamics QP has no solution (or the solver failed to find one).

    Attributes:
        problem: a copy of the QP data of the failed tick, for inspection and replay.
        status: the solver's status name.
    """

    def __init__(self, message: str, problem: InverseDynamicsProblem, status: str) -> None:
        super().__init__(message)
        self.problem = problem
        self.status = status


class UnreachableFootError(ControlError):
    """A foot target that no leg posture reaches; the message names the leg and the distance.

    Attributes:
        leg: the leg's name (``FL``, ``FR``, ``RL``, ``RR``).
        target_in_base: [m] (3,) the target, base frame.
    """

    def __init__(self, message: str, leg: str, target_in_base: tuple[float, float, float]) -> None:
        super().__init__(message)
        self.leg = leg
        self.target_in_base = target_in_base
