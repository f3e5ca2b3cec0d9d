"""Exceptions raised by :mod:`player.safety`."""

from player.exceptions import PlayerError


class SafetyFilterError(PlayerError):
    """The safety filter was given a bad parameter or bad geometry; the message names it."""
