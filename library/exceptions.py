"""Exceptions raised by the ``library`` package.

Every message starts with the file (or trajectory name) concerned, then names the problem.
"""


class LibraryError(Exception):
    """Base class of every error raised by ``library``."""


class TrajectoryNotFoundError(LibraryError, LookupError):
    """No trajectory of that name or path exists; the message lists the available names."""


class CorruptFileError(LibraryError):
    """The file is truncated, not a trajectory file, or its contents fail their checksums."""


class SchemaVersionError(LibraryError):
    """The file has no schema version or one this code does not read."""


class RobotMismatchError(LibraryError):
    """The trajectory was made for a different robot description (content hash)."""


class ColumnMismatchError(LibraryError):
    """The trajectory was made for a column whose transition geometry differs; names the field."""


class InvalidTrajectoryError(LibraryError, ValueError):
    """The trajectory's data is inconsistent: shapes, NaN/inf, time grid, contact schedule."""


class FrameError(LibraryError, ValueError):
    """A frame transform is not rigid, or a trajectory is in the wrong frame for the operation."""
