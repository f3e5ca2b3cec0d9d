"""What a trajectory file records besides its arrays: provenance, solver report, geometry.

:class:`TrajectoryMetadata` is stored as one JSON document inside the file (see
:mod:`library.file_format`); every field here is a JSON scalar or a flat dataclass of them.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import subprocess
from dataclasses import dataclass, fields
from pathlib import Path

from models import ColumnGeometry

SCHEMA_VERSION = 1  # bump on any change of the file layout or of a field's meaning
PACKAGE_NAME = "column-inspect"
_REPO_ROOT = Path(__file__).resolve().parents[1]
TRAJECTORY_KINDS = ("transition_down", "transition_up", "pre_motion", "post_motion")


@dataclass(frozen=True, slots=True)
class TransitionGeometry:
    """The column numbers a transition depends on [m] (``ColumnGeometry.transition_geometry``).

    Trajectories are written in the manway frame, so tray radius and manway placement do
    not matter; these four do.

    Attributes:
        tray_spacing: [m] vertical distance between the top surfaces of adjacent trays.
        plate_thickness: [m] plate thickness.
        manway_length: [m] long side of the manway.
        manway_width: [m] short side of the manway.
    """

    tray_spacing: float
    plate_thickness: float
    manway_length: float
    manway_width: float

    TOLERANCE = 1e-9  # [m] two geometries closer than this in every field are the same

    @classmethod
    def from_column(cls, column: ColumnGeometry) -> TransitionGeometry:
        """The transition geometry of ``column``."""
        return cls(**{k: float(v) for k, v in column.transition_geometry().items()})

    def differences(self, other: TransitionGeometry) -> list[str]:
        """One line per field where ``other`` (the column) differs from ``self`` (the file)."""
        lines = []
        for f in fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            if not abs(mine - theirs) <= self.TOLERANCE:
                lines.append(
                    f"{f.name}: trajectory made for {mine:.6g} m, column has {theirs:.6g} m"
                )
        return lines


@dataclass(frozen=True, slots=True)
class SolverReport:
    """How the optimiser finished.

    Attributes:
        status: the solver's return status, e.g. IPOPT's ``"Solve_Succeeded"``.
        iterations: [-] solver iterations.
        objective: [-] final cost (units of the optimiser's weighted cost).
        max_constraint_violation: [SI units of each constraint] largest violation at the
            solution (IPOPT's primal infeasibility).
        solve_time: [s] wall-clock time of the solve.
    """

    status: str
    iterations: int
    objective: float
    max_constraint_violation: float
    solve_time: float


@dataclass(frozen=True, slots=True)
class TrajectoryMetadata:
    """Everything about a trajectory that is not a time series.

    Attributes:
        name: library name, also the file stem (``down`` -> ``down.npz``).
        kind: one of :data:`TRAJECTORY_KINDS`.
        robot_hash: ``models.RobotModel().content_hash`` of the robot it was made for.
        geometry: the column geometry it was made for.
        solver: the optimiser's report.
        code_version: package version and git commit that made it, e.g.
            ``"0.1.0+git.1c47958...(.dirty)"``.
        created: creation time, ISO 8601 UTC (``"2026-12-12T11:40:00+00:00"``).
        schema_version: file-format version, :data:`SCHEMA_VERSION` when written by this code.
        notes: free text (start and end poses, solver options...).
    """

    name: str
    kind: str
    robot_hash: str
    geometry: TransitionGeometry
    solver: SolverReport
    code_version: str
    created: str
    schema_version: int = SCHEMA_VERSION
    notes: str = ""

    @classmethod
    def stamp(
        cls,
        name: str,
        kind: str,
        robot_hash: str,
        column: ColumnGeometry,
        solver: SolverReport,
        notes: str = "",
    ) -> TrajectoryMetadata:
        """Metadata for a trajectory made now, by this code, for ``column``."""
        return cls(
            name=name,
            kind=kind,
            robot_hash=robot_hash,
            geometry=TransitionGeometry.from_column(column),
            solver=solver,
            code_version=code_version(),
            created=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            notes=notes,
        )


def code_version() -> str:
    """Package version, plus ``+git.<commit>`` (and ``.dirty``) when run from a git checkout."""
    try:
        version = importlib.metadata.version(PACKAGE_NAME)
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=_REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=5.0,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=_REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=5.0,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version
    return f"{version}+git.{commit}" + (".dirty" if dirty else "")
