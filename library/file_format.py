"""The trajectory file format (schema version :data:`~library.metadata.SCHEMA_VERSION`).

Container: a NumPy ``.npz`` archive (a zip of ``.npy`` arrays, deflate-compressed), read
with ``allow_pickle=False``. Why: it adds no dependency beyond numpy; it stores float64
arrays bit-exactly with their dtype and shape; the zip's per-member CRC-32 catches most
corruption and truncation, and the SHA-256 of each array recorded in the metadata catches
the rest; and it is a few lines to read from any language. HDF5 would add h5py and a C
library for no gain at this size (a transition is ~100 kB); MCAP is a log format for
streams of messages, not for one bundle of arrays.

Members (``N`` knots, ``P`` contact phases, ``nc = len(CONTACT_NAMES)``):

- ``metadata``: uint8 (bytes,), a UTF-8 JSON document, below.
- ``t``: float64 (N,), time grid [s], strictly increasing.
- ``q``: float64 (N, nq), configurations, pinocchio order; base pose in the manway frame.
- ``v``: float64 (N, nv), velocities; base twist in the base frame.
- ``tau``: float64 (N, n_act), actuator torques [N m or N].
- ``contact_forces``: float64 (N, nc, 3), forces on the robot [N], manway-frame axes.
- ``phase_times``: float64 (P, 2), start and end of each contact phase [s].
- ``phase_contacts``: bool (P, nc), which contacts are active in each phase.

The JSON document holds ``format`` (:data:`FORMAT_ID`), ``schema_version``, the
:class:`~library.metadata.TrajectoryMetadata` fields (``geometry`` and ``solver`` as
objects), ``contact_names``, ``frame`` (always ``"manway"``) and ``arrays``: for each
array member its dtype, shape and SHA-256. Python's JSON writes floats as their shortest
round-tripping repr, so metadata floats survive exactly too.

:func:`load` checks, in this order, each failure an error naming the file: the container
reads (:class:`CorruptFileError`), the schema version (:class:`SchemaVersionError`), the
metadata fields and array checksums (:class:`CorruptFileError`), the robot hash
(:class:`RobotMismatchError`), the column geometry (:class:`ColumnMismatchError`, naming
each differing field), then the data itself (:class:`InvalidTrajectoryError`: shapes,
NaN/inf by array, time grid, quaternions, schedule).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from library.exceptions import (
    ColumnMismatchError,
    CorruptFileError,
    FrameError,
    InvalidTrajectoryError,
    LibraryError,
    RobotMismatchError,
    SchemaVersionError,
)
from library.index import DATA_DIR, FILE_SUFFIX, resolve
from library.metadata import SCHEMA_VERSION, SolverReport, TrajectoryMetadata, TransitionGeometry
from library.trajectory import CONTACT_NAMES, MANWAY_FRAME, ContactSchedule, Trajectory
from library.validation import validate_trajectory
from models import ColumnGeometry, default_column
from models.robot_description import description_hash

FORMAT_ID = "column-inspect trajectory"
_METADATA = "metadata"
_ARRAYS = ("t", "q", "v", "tau", "contact_forces", "phase_times", "phase_contacts")


def save(trajectory: Trajectory, path: str | Path = DATA_DIR) -> Path:
    """Validate ``trajectory`` and write it to ``path`` atomically.

    Args:
        trajectory: a manway-frame trajectory stamped with the current schema version.
        path: the file (its stem must be the trajectory's name, suffix ``.npz``) or a
            directory (existing, or any path without a suffix; created if needed) to
            write ``<name>.npz`` into; defaults to the committed library.

    Returns:
        The file written.

    Raises:
        InvalidTrajectoryError: the trajectory is inconsistent, or the file name is not
            ``<name>.npz``.
        FrameError: the trajectory is not in the manway frame.
    """
    path = Path(path)
    if path.is_dir() or not path.suffix:
        path = path / f"{trajectory.name}{FILE_SUFFIX}"
    if path.name != f"{trajectory.name}{FILE_SUFFIX}":
        raise InvalidTrajectoryError(
            f"{path}: a trajectory named {trajectory.name!r} must be saved as "
            f"{trajectory.name}{FILE_SUFFIX}"
        )
    if trajectory.frame != MANWAY_FRAME:
        raise FrameError(
            f"{path}: trajectory is in frame {trajectory.frame!r}; the library "
            f"stores {MANWAY_FRAME!r}-frame trajectories only"
        )
    if trajectory.metadata.schema_version != SCHEMA_VERSION:
        raise SchemaVersionError(
            f"{path}: metadata says schema version "
            f"{trajectory.metadata.schema_version}, this code writes "
            f"{SCHEMA_VERSION}"
        )
    validate_trajectory(trajectory, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_unvalidated(trajectory, path)
    return path


def write_unvalidated(trajectory: Trajectory, path: Path) -> None:
    """Write ``trajectory`` as is, atomically. For tests that craft bad files: use :func:`save`."""
    arrays = {
        **trajectory.arrays(),
        "phase_times": trajectory.schedule.times(),
        "phase_contacts": trajectory.schedule.active_mask(CONTACT_NAMES),
    }
    arrays = {k: np.ascontiguousarray(a) for k, a in arrays.items()}
    document = dataclasses.asdict(trajectory.metadata)
    document.update(
        format=FORMAT_ID,
        contact_names=list(CONTACT_NAMES),
        frame=trajectory.frame,
        arrays={k: _describe(a) for k, a in arrays.items()},
    )
    encoded = json.dumps(document, indent=1, default=_numpy_scalar).encode("utf-8")
    members = {_METADATA: np.frombuffer(encoded, dtype=np.uint8), **arrays}
    temporary = path.with_name(f".{path.name}.tmp")
    try:
        with temporary.open("wb") as stream:
            np.savez_compressed(stream, **members)  # type: ignore[arg-type]
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def load(
    path_or_name: str | Path,
    robot_hash: str | None = None,
    column: ColumnGeometry | None = None,
    directory: str | Path = DATA_DIR,
) -> Trajectory:
    """Read and validate a trajectory.

    Args:
        path_or_name: a library name (``"down"``, looked up in ``directory``) or a path.
        robot_hash: the robot it must be made for; default: the current robot description
            (``models.RobotModel().content_hash``).
        column: the column it will be played in; default: ``models.default_column()``.
            Only its transition geometry matters (tray spacing, plate thickness, manway
            size), not tray radius or manway placement.
        directory: where names are looked up; default: the committed library.

    Returns:
        The trajectory, arrays read-only, in the manway frame.

    Raises:
        TrajectoryNotFoundError, CorruptFileError, SchemaVersionError, RobotMismatchError,
        ColumnMismatchError, InvalidTrajectoryError: each naming the file and the problem.
    """
    path = resolve(path_or_name, directory)
    robot_hash = description_hash() if robot_hash is None else robot_hash
    column = default_column() if column is None else column
    document, members = _read_container(path)
    trajectory = _decode(path, document, members)
    if trajectory.metadata.robot_hash != robot_hash:
        raise RobotMismatchError(
            f"{path}: made for robot description {trajectory.metadata.robot_hash[:16]}..., "
            f"this robot is {robot_hash[:16]}...; regenerate it (`make library`)"
        )
    differences = trajectory.metadata.geometry.differences(TransitionGeometry.from_column(column))
    if differences:
        raise ColumnMismatchError(
            f"{path}: column geometry differs from {column.source}: " + "; ".join(differences)
        )
    validate_trajectory(trajectory, str(path))
    if path.name != f"{trajectory.name}{FILE_SUFFIX}":
        raise InvalidTrajectoryError(
            f"{path}: holds trajectory {trajectory.name!r}; the file "
            f"must be named {trajectory.name}{FILE_SUFFIX}"
        )
    return trajectory


def _numpy_scalar(value: object) -> object:
    """JSON fallback: numpy scalars (``np.int64`` iterations, say) as Python numbers."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"metadata value {value!r} of type {type(value).__name__} is not JSON")


def _describe(array: np.ndarray) -> dict[str, Any]:
    return {"dtype": array.dtype.str, "shape": list(array.shape), "sha256": _digest(array)}


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def _read_container(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The JSON document and the arrays; any failure to parse is corruption."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            members = {key: archive[key] for key in archive.files}
        raw = members.pop(_METADATA, None)
        if raw is None:
            raise CorruptFileError(f"{path}: no {_METADATA!r} entry; not a trajectory file")
        document = json.loads(raw.tobytes().decode("utf-8"))
    except LibraryError:
        raise
    except Exception as error:  # zip, zlib, npy header, UTF-8 and JSON errors alike
        raise CorruptFileError(
            f"{path}: corrupt or truncated file ({type(error).__name__}: {error})"
        ) from error
    if not isinstance(document, dict) or document.get("format") != FORMAT_ID:
        raise CorruptFileError(f"{path}: not a trajectory file (format is not {FORMAT_ID!r})")
    version = document.get("schema_version")
    if version is None:
        raise SchemaVersionError(f"{path}: no schema version")
    if isinstance(version, bool) or version != SCHEMA_VERSION:
        raise SchemaVersionError(
            f"{path}: schema version {version!r}, this code reads version {SCHEMA_VERSION}; "
            "regenerate the file (`make library`)"
        )
    return document, members


def _decode(path: Path, document: dict[str, Any], members: dict[str, np.ndarray]) -> Trajectory:
    def field(source: dict[str, Any], key: str, kind: type | tuple[type, ...], where: str = ""):
        value = source.get(key)
        if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
            raise CorruptFileError(
                f"{path}: metadata field {where}{key!r} missing or not "
                f"{getattr(kind, '__name__', kind)}: {value!r}"
            )
        return value

    described = field(document, "arrays", dict)
    if set(described) != set(_ARRAYS) or set(members) != set(_ARRAYS):
        raise CorruptFileError(
            f"{path}: expected arrays {sorted(_ARRAYS)}, metadata lists "
            f"{sorted(described)}, file holds {sorted(members)}"
        )
    for key in _ARRAYS:
        array, expected = members[key], described[key]
        if not isinstance(expected, dict) or expected != _describe(array):
            raise CorruptFileError(
                f"{path}: array {key!r} fails its checksum (dtype, shape "
                "or contents changed since it was written)"
            )
        array.setflags(write=False)
    names = tuple(field(document, "contact_names", list))
    if names != CONTACT_NAMES:
        raise InvalidTrajectoryError(f"{path}: contact_names {names} differ from {CONTACT_NAMES}")
    if field(document, "frame", str) != MANWAY_FRAME:
        raise InvalidTrajectoryError(
            f"{path}: frame {document['frame']!r}, expected {MANWAY_FRAME!r}"
        )
    number = (int, float)
    raw_geometry = field(document, "geometry", dict)
    raw_solver = field(document, "solver", dict)
    metadata = TrajectoryMetadata(
        name=field(document, "name", str),
        kind=field(document, "kind", str),
        robot_hash=field(document, "robot_hash", str),
        geometry=TransitionGeometry(
            **{
                f.name: float(field(raw_geometry, f.name, number, "geometry."))
                for f in dataclasses.fields(TransitionGeometry)
            }
        ),
        solver=SolverReport(
            status=field(raw_solver, "status", str, "solver."),
            iterations=field(raw_solver, "iterations", int, "solver."),
            objective=float(field(raw_solver, "objective", number, "solver.")),
            max_constraint_violation=float(
                field(raw_solver, "max_constraint_violation", number, "solver.")
            ),
            solve_time=float(field(raw_solver, "solve_time", number, "solver.")),
        ),
        code_version=field(document, "code_version", str),
        created=field(document, "created", str),
        schema_version=document["schema_version"],
        notes=field(document, "notes", str),
    )
    times, mask = members["phase_times"], members["phase_contacts"]
    if (
        times.dtype != np.float64
        or mask.dtype != np.bool_
        or times.ndim != 2
        or mask.ndim != 2
        or times.shape[0] != mask.shape[0]
        or times.shape[1] != 2
        or mask.shape[1] != len(CONTACT_NAMES)
    ):
        raise InvalidTrajectoryError(
            f"{path}: phase_times {times.dtype} {times.shape} and phase_contacts "
            f"{mask.dtype} {mask.shape}: expected float64 (P, 2) and bool "
            f"(P, {len(CONTACT_NAMES)})"
        )
    return Trajectory(
        metadata=metadata,
        t=members["t"],
        q=members["q"],
        v=members["v"],
        tau=members["tau"],
        contact_forces=members["contact_forces"],
        schedule=ContactSchedule.from_arrays(times, mask),
    )
