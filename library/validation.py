"""Consistency checks of a :class:`~library.trajectory.Trajectory`, shared by save and load.

Every failure raises :class:`~library.exceptions.InvalidTrajectoryError` whose message
starts with ``source`` (the file) and names the array or field at fault.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from library.exceptions import InvalidTrajectoryError
from library.metadata import TRAJECTORY_KINDS
from library.robot_dimensions import current_robot_dimensions
from library.trajectory import CONTACT_NAMES, Trajectory

NAME_PATTERN = re.compile(r"[a-z0-9][a-z0-9_\-]*")
QUATERNION_NORM_TOLERANCE = 1e-6  # [-] allowed | |quat| - 1 | of the base orientation
SCHEDULE_TOLERANCE = 1e-9  # [s] allowed gap between phases, and to the grid's ends
_BASE_NQ, _BASE_NV = 7, 6  # free-flyer: position + quaternion, linear + angular velocity


def validate_trajectory(trajectory: Trajectory, source: str) -> None:
    """Raise :class:`InvalidTrajectoryError` naming ``source`` if anything is inconsistent.

    Checked: name and kind; dtypes and shapes of t (N,), q (N, nq), v (N, nv),
    tau (N, n_act), contact_forces (N, n_contacts, 3), with nq, nv, n_act those of the
    current robot when the trajectory's robot hash is the current one; every value finite;
    t strictly increasing; unit base quaternions; a contiguous contact schedule covering
    [t_0, t_N-1].
    """

    def fail(message: str) -> InvalidTrajectoryError:
        return InvalidTrajectoryError(f"{source}: {message}")

    meta = trajectory.metadata
    if not NAME_PATTERN.fullmatch(meta.name):
        raise fail(f"name {meta.name!r} must match {NAME_PATTERN.pattern}")
    if meta.kind not in TRAJECTORY_KINDS:
        raise fail(f"kind {meta.kind!r} is not one of {TRAJECTORY_KINDS}")

    arrays = trajectory.arrays()
    ndims = {"t": 1, "q": 2, "v": 2, "tau": 2, "contact_forces": 3}
    for key, array in arrays.items():
        if not isinstance(array, np.ndarray) or array.dtype != np.float64:
            kind = getattr(array, "dtype", type(array).__name__)
            raise fail(f"{key}: expected a float64 array, got {kind}")
        if array.ndim != ndims[key]:
            raise fail(f"{key}: expected {ndims[key]} dimensions, got shape {array.shape}")
    n = trajectory.t.shape[0]
    if n < 2:
        raise fail(f"t: need at least 2 knots, got {n}")
    for key, array in arrays.items():
        if array.shape[0] != n:
            raise fail(f"{key}: has {array.shape[0]} knots, t has {n}")
    if trajectory.q.shape[1] < _BASE_NQ or trajectory.v.shape[1] < _BASE_NV:
        raise fail(
            f"q {trajectory.q.shape} / v {trajectory.v.shape}: too few columns for a floating base"
        )
    current_hash, dims = current_robot_dimensions()
    if meta.robot_hash == current_hash:
        for key, width in (("q", dims.nq), ("v", dims.nv), ("tau", dims.n_act)):
            if arrays[key].shape[1] != width:
                raise fail(f"{key}: has {arrays[key].shape[1]} columns, the robot has {width}")
    if trajectory.contact_forces.shape[1:] != (len(CONTACT_NAMES), 3):
        raise fail(
            f"contact_forces: expected shape (N, {len(CONTACT_NAMES)}, 3) for "
            f"{CONTACT_NAMES}, got {trajectory.contact_forces.shape}"
        )
    for key, array in arrays.items():
        bad = ~np.isfinite(array)
        if bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            raise fail(f"{key}: non-finite value {array[index]} at index {index}")

    steps = np.diff(trajectory.t)
    if not (steps > 0.0).all():
        k = int(np.argmax(steps <= 0.0))
        raise fail(
            f"t: time grid not strictly increasing at knot {k + 1} "
            f"({trajectory.t[k]!r} s then {trajectory.t[k + 1]!r} s)"
        )
    norms = np.linalg.norm(trajectory.q[:, 3:7], axis=1)
    if not (np.abs(norms - 1.0) <= QUATERNION_NORM_TOLERANCE).all():
        k = int(np.argmax(np.abs(norms - 1.0)))
        raise fail(f"q: base quaternion at knot {k} has norm {norms[k]!r}, expected 1")
    _validate_schedule(trajectory, fail)


def _validate_schedule(
    trajectory: Trajectory, fail: Callable[[str], InvalidTrajectoryError]
) -> None:
    phases = trajectory.schedule.phases
    if not phases:
        raise fail("schedule: no contact phase")
    expected_start = trajectory.start_time
    for k, phase in enumerate(phases):
        where = f"schedule: phase {k}"
        if not (np.isfinite(phase.start) and np.isfinite(phase.end)):
            raise fail(f"{where}: non-finite time ({phase.start}, {phase.end})")
        if not phase.start < phase.end:
            raise fail(f"{where}: starts at {phase.start} s, not before its end {phase.end} s")
        if abs(phase.start - expected_start) > SCHEDULE_TOLERANCE:
            raise fail(
                f"{where}: starts at {phase.start} s, expected {expected_start} s "
                "(phases must be contiguous from the first knot)"
            )
        unknown = set(phase.active) - set(CONTACT_NAMES)
        if unknown:
            raise fail(f"{where}: unknown contacts {sorted(unknown)} (known: {CONTACT_NAMES})")
        expected_start = phase.end
    if abs(phases[-1].end - trajectory.end_time) > SCHEDULE_TOLERANCE:
        raise fail(
            f"schedule: last phase ends at {phases[-1].end} s, the time grid at "
            f"{trajectory.end_time} s"
        )
