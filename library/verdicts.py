"""Verdicts: what playing a library entry in physics showed, bound to what it depended on.

``python -m player verify`` plays each entry at each tray where it applies and records
one :class:`Verdict` per (entry, tray) in ``<library dir>/verdicts.json``. A verdict is
bound to the SHA-256 of the entry's file, the robot description's hash, a hash of the
controller configuration that played it, and the geometry the motion meets expressed in the
manway frame (:class:`MotionGeometry`): a verdict never travels to another file, robot,
controller or column geometry. Before a mission plays an entry, :func:`require` looks for
a passing verdict and otherwise says what failed or that none exists, and what to run.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

from library.exceptions import LibraryError
from library.index import DATA_DIR

VERDICTS_FILE = "verdicts.json"
GEOMETRY_DIGITS = 4  # geometry numbers compared after rounding to 0.1 mm (or 1e-4 rad, -)


class UnverifiedError(LibraryError):
    """An entry has no passing verdict for this file, robot, controller and geometry."""


@dataclass(frozen=True, slots=True)
class MotionGeometry:
    """The column as the motion meets it, in the (possibly turned) manway frame.

    Numbers are rounded to :data:`GEOMETRY_DIGITS` so that two columns that place the same
    geometry around the motion compare equal; a feature far from the motion's footprint is
    recorded as ``None`` ("clear"), so it does not bind the verdict.

    Attributes:
        tray_spacing: [m].
        plate_thickness: [m].
        manway_length: [m] this tray's manway, long side.
        manway_width: [m] short side.
        friction: [-] foot-plate coefficient.
        lower_hole: (x [m], y [m], yaw [rad]) of the lower tray's manway in this manway's
            frame, or None when clear of the footprint.
        upper_rim: (x, y [m] of the tray centre, radius [m]) of this tray's rim, or None.
        lower_rim: the same for the lower tray, or None.
    """

    tray_spacing: float
    plate_thickness: float
    manway_length: float
    manway_width: float
    friction: float
    lower_hole: tuple[float, float, float] | None
    upper_rim: tuple[float, float, float] | None
    lower_rim: tuple[float, float, float] | None

    def key(self) -> dict:
        """A JSON-comparable form, rounded."""

        def rounded(value):  # noqa: ANN001, ANN202 - numbers, tuples or None
            if value is None:
                return None
            if isinstance(value, tuple | list):
                return [rounded(v) for v in value]
            return round(float(value), GEOMETRY_DIGITS) + 0.0  # -0.0 -> 0.0

        return {name: rounded(value) for name, value in asdict(self).items()}


@dataclass(frozen=True, slots=True)
class Verdict:
    """One entry played at one tray.

    Attributes:
        entry: library name (``down``).
        tray: the manway's tray it was played through (informational).
        turned: whether it was played in the manway frame turned by pi.
        passed: every criterion met.
        failed: the criteria not met, ``name: measured (bound)`` each.
        measured: criterion name -> the measured value (SI units).
        file_hash: SHA-256 of the entry's file.
        robot_hash: the robot description's hash.
        controller_hash: hash of the playing controller's configuration.
        geometry: :meth:`MotionGeometry.key` of the geometry met.
    """

    entry: str
    tray: int
    turned: bool
    passed: bool
    failed: list[str]
    measured: dict[str, float]
    file_hash: str
    robot_hash: str
    controller_hash: str
    geometry: dict = field(default_factory=dict)

    def binds(self, other: Verdict) -> bool:
        """Whether both are about the same file, robot, controller and geometry."""
        return (
            self.entry == other.entry
            and self.file_hash == other.file_hash
            and self.robot_hash == other.robot_hash
            and self.controller_hash == other.controller_hash
            and self.geometry == other.geometry
        )


def file_hash(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def config_hash(config: object) -> str:
    """SHA-256 of a configuration's ``repr`` (frozen dataclasses of numbers print exactly)."""
    return hashlib.sha256(repr(config).encode()).hexdigest()


def read(directory: str | Path = DATA_DIR) -> list[Verdict]:
    """The verdicts recorded in ``directory`` (none if there is no file).

    Raises:
        LibraryError: the file exists but is not a list of verdicts.
    """
    path = Path(directory) / VERDICTS_FILE
    if not path.is_file():
        return []
    try:
        raw = json.loads(path.read_text())
        verdicts = []
        for item in raw:
            item["measured"] = {k: float(v) for k, v in item["measured"].items()}
            verdicts.append(Verdict(**item))
        return verdicts
    except (ValueError, TypeError) as error:
        raise LibraryError(
            f"{path}: not a verdicts file ({error}); run `python -m player verify`"
        ) from None


def record(verdict: Verdict, directory: str | Path = DATA_DIR) -> Path:
    """Add ``verdict``, replacing any earlier one with the same bindings and tray, and
    dropping those of the same entry's earlier files (no longer in the library, they can
    never bind again)."""
    directory = Path(directory)
    kept = [
        v
        for v in read(directory)
        if not (v.binds(verdict) and v.tray == verdict.tray)
        and not (v.entry == verdict.entry and v.file_hash != verdict.file_hash)
    ]
    kept.append(verdict)
    kept.sort(key=lambda v: (v.entry, v.tray, v.turned))
    path = directory / VERDICTS_FILE
    items = [asdict(v) for v in kept]
    for item in items:  # JSON has no inf or nan: write them as strings, read back as floats
        item["measured"] = {
            k: (v if math.isfinite(v) else str(v)) for k, v in item["measured"].items()
        }
    path.write_text(json.dumps(items, indent=1, sort_keys=True) + "\n")
    return path


def require(wanted: Verdict, directory: str | Path = DATA_DIR) -> Verdict:
    """The passing verdict that binds ``wanted`` (its ``passed``/``measured`` are ignored).

    Raises:
        UnverifiedError: none passed for this file, robot, controller and geometry; the
            message names the entry, the tray and the failed criteria, or says it was
            never verified, and gives the command to run.
    """
    found = [v for v in read(directory) if v.binds(wanted)]
    passing = [v for v in found if v.passed]
    if passing:
        return passing[0]
    command = f"python -m player verify --library {directory} --only {wanted.entry}"
    if found:
        failed = "; ".join(found[0].failed)
        raise UnverifiedError(
            f"{wanted.entry} at tray {wanted.tray}: failed verification ({failed}); fix the "
            f"entry (make library) and run `{command}`, or pass --allow-unverified"
        )
    raise UnverifiedError(
        f"{wanted.entry} at tray {wanted.tray}: never verified for this file, robot, "
        f"controller and geometry; run `{command}`, or pass --allow-unverified"
    )
