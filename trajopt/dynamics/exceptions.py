"""Errors of :mod:`trajopt.dynamics`."""

from __future__ import annotations

from trajopt.exceptions import TrajoptError


class DynamicsError(TrajoptError):
    """Base class of the errors raised while building the CasADi dynamics of a robot."""


class UnsupportedJointError(DynamicsError):
    """The pinocchio model holds a joint type this package cannot write symbolically."""


class UnknownFrameError(DynamicsError):
    """A frame name that the robot model does not have."""
