"""The trajectory library: versioned files of optimised motions, validated on load.

Import direction: ``models`` <- ``library`` <- {``trajopt``, ``player``}; this package
imports only numpy, the standard library and ``models``.

Producing one (trajopt)::

    metadata = library.TrajectoryMetadata.stamp(
        name="down", kind="transition_down", robot_hash=robot.content_hash, column=column,
        solver=library.SolverReport(status, iterations, objective, max_violation, solve_time),
        notes="start: ..., end: ...")
    schedule = library.ContactSchedule(phases=(
        library.ContactPhase(0.0, 0.4, frozenset(library.CONTACT_NAMES[:4])), ...))
    library.save(library.Trajectory(metadata, t, q, v, tau, contact_forces, schedule), out_dir)

Playing one (player)::

    trajectory = library.load("down", robot_hash=robot.content_hash, column=column)
    sampler = library.TrajectorySampler(library.trajectory_in_world(trajectory, column, 0))
    q_d, v_d, tau_ff = sampler.buffers()
    sampler.sample(t, q_d, v_d, tau_ff)  # every tick, no allocation
"""

from library.exceptions import (
    ColumnMismatchError,
    CorruptFileError,
    FrameError,
    InvalidTrajectoryError,
    LibraryError,
    RobotMismatchError,
    SchemaVersionError,
    TrajectoryNotFoundError,
)
from library.file_format import FORMAT_ID, load, save
from library.frames import (
    trajectory_in_world,
    transform_trajectory,
    transform_transition_to_world,
)
from library.index import BUILT_DIR, DATA_DIR, available, directory_for
from library.metadata import (
    SCHEMA_VERSION,
    TRAJECTORY_KINDS,
    SolverReport,
    TrajectoryMetadata,
    TransitionGeometry,
    code_version,
)
from library.sampler import TrajectorySampler
from library.trajectory import CONTACT_NAMES, ContactPhase, ContactSchedule, Trajectory
from library.validation import validate_trajectory

__all__ = [
    "CONTACT_NAMES",
    "BUILT_DIR",
    "DATA_DIR",
    "FORMAT_ID",
    "SCHEMA_VERSION",
    "TRAJECTORY_KINDS",
    "ColumnMismatchError",
    "ContactPhase",
    "ContactSchedule",
    "CorruptFileError",
    "FrameError",
    "InvalidTrajectoryError",
    "LibraryError",
    "RobotMismatchError",
    "SchemaVersionError",
    "SolverReport",
    "Trajectory",
    "TrajectoryMetadata",
    "TrajectoryNotFoundError",
    "TrajectorySampler",
    "TransitionGeometry",
    "available",
    "code_version",
    "directory_for",
    "load",
    "save",
    "trajectory_in_world",
    "transform_trajectory",
    "transform_transition_to_world",
    "validate_trajectory",
]
