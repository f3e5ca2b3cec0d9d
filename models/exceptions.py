"""Exceptions raised by the ``models`` package."""


class ModelError(Exception):
    """Base class of every error raised by ``models``."""


class ColumnConfigError(ModelError, ValueError):
    """A column description is invalid; the message names the file and the field."""


class RobotModelError(ModelError):
    """The robot description could not be built or does not match expectations."""
