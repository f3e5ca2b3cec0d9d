"""The committed library: ``library/data/<name>.npz``, found by name."""

from __future__ import annotations

from pathlib import Path

from library.exceptions import TrajectoryNotFoundError
from library.validation import NAME_PATTERN
from models.column import ColumnGeometry, default_column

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


BUILT_DIR = DATA_DIR.parent / "built"  # libraries made for other column geometries


def directory_for(column: ColumnGeometry) -> Path:
    """Where the library for ``column`` lives: the committed one for the default geometry,
    else ``library/built/<geometry>/`` (``make library COLUMN=FILE`` writes there, so a
    build for another column never overwrites the committed files).

    The geometry is what a transition depends on: tray spacing, plate thickness, manway
    size and friction, in mm and hundredths.
    """
    mine, default = _geometry_name(column), _geometry_name(default_column())
    return DATA_DIR if mine == default else BUILT_DIR / mine


def _geometry_name(column: ColumnGeometry) -> str:
    g = column.transition_geometry()
    return (
        f"spacing{1000 * g['tray_spacing']:.1f}mm_plate{1000 * g['plate_thickness']:.2f}mm_"
        f"manway{1000 * g['manway_length']:.1f}x{1000 * g['manway_width']:.1f}mm_"
        f"friction{column.friction:.2f}"
    )
