"""Errors of :mod:`trajopt` (the transition optimiser)."""

from __future__ import annotations


class TrajoptError(Exception):
    """Base class of the errors raised while building or solving a transition."""


class ScheduleError(TrajoptError):
    """A contact schedule or phase description is inconsistent (the message names it)."""


class SolveError(TrajoptError):
    """IPOPT did not reach a feasible point; ``problem`` and ``report`` say which and how."""

    def __init__(self, message: str, problem: object = None, report: object = None) -> None:
        super().__init__(message)
        self.problem = problem
        self.report = report


class SequenceError(TrajoptError):
    """The contact-sequence MIQP of an intermediate motion found no sequence (the message
    names the entry, the horizons tried and the limbs); ``problem`` is what was solved."""

    def __init__(self, message: str, problem: object = None) -> None:
        super().__init__(message)
        self.problem = problem


class ReachError(TrajoptError):
    """A limb cannot reach a point (the message names the limb, the point and the step)."""
