"""The committed library: ``library/data/<name>.npz``, found by name."""

from __future__ import annotations

from pathlib import Path

from library.exceptions import TrajectoryNotFoundError
from library.validation import NAME_PATTERN

DATA_DIR = Path(__file__).resolve().parent / "data"
FILE_SUFFIX = ".npz"


def available(directory: str | Path = DATA_DIR) -> tuple[str, ...]:
    """Names of the trajectories in ``directory`` (default: the committed library), sorted."""
    directory = Path(directory)
    if not directory.is_dir():
        return ()
    return tuple(sorted(p.stem for p in directory.glob(f"*{FILE_SUFFIX}") if p.is_file()))


def resolve(path_or_name: str | Path, directory: str | Path = DATA_DIR) -> Path:
    """The file of a trajectory given by name (``"down"``) or by path (``"out/down.npz"``).

    A :class:`~pathlib.Path`, or a string with a directory separator or the ``.npz``
    suffix, is a path; any other string is a name looked up in ``directory``.

    Raises:
        TrajectoryNotFoundError: no such file; for a name, the message lists the available
            ones.
    """
    if isinstance(path_or_name, Path) or "/" in path_or_name or path_or_name.endswith(FILE_SUFFIX):
        path = Path(path_or_name)
        if not path.is_file():
            raise TrajectoryNotFoundError(f"{path}: no such trajectory file")
        return path
    if not NAME_PATTERN.fullmatch(path_or_name):
        raise TrajectoryNotFoundError(
            f"{path_or_name!r}: not a trajectory name (names match {NAME_PATTERN.pattern})"
        )
    path = Path(directory) / f"{path_or_name}{FILE_SUFFIX}"
    if not path.is_file():
        names = ", ".join(available(directory)) or "none; run `make library`"
        raise TrajectoryNotFoundError(
            f"{path}: no trajectory named {path_or_name!r} (available: {names})"
        )
    return path
