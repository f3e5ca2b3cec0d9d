"""Exceptions raised by :mod:`player.gait`."""

from player.exceptions import PlayerError


class GaitError(PlayerError):
    """A gait parameter, foothold or trajectory request is invalid; the message names it."""
