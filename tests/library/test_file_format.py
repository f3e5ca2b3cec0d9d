"""Round trip and every refusal of the trajectory file format."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import zipfile

import numpy as np
import pytest

import library
from library import (
    ColumnMismatchError,
    CorruptFileError,
    InvalidTrajectoryError,
    LibraryError,
    RobotMismatchError,
    SchemaVersionError,
)
from library.file_format import write_unvalidated
from models import Manway

from .conftest import synthetic_trajectory

ARRAYS = ("t", "q", "v", "tau", "contact_forces")


def assert_identical(a: library.Trajectory, b: library.Trajectory) -> None:
    for key in ARRAYS:
        x, y = getattr(a, key), getattr(b, key)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert x.tobytes() == y.tobytes(), key  # bit-exact
    assert a.metadata == b.metadata
    assert a.schedule == b.schedule
    assert a.frame == b.frame


def test_round_trip_is_bit_exact(tmp_path, trajectory, robot, column):
    path = library.save(trajectory, tmp_path)
    assert path == tmp_path / "down.npz"
    loaded = library.load(path, robot_hash=robot.content_hash, column=column)
    assert_identical(trajectory, loaded)
    assert loaded.metadata.solver.objective == 1.0 / 3.0
    assert loaded.metadata.geometry == library.TransitionGeometry.from_column(column)
    assert loaded.metadata.schema_version == library.SCHEMA_VERSION
    assert loaded.metadata.code_version.startswith(library.code_version().split("+")[0])
    assert not loaded.q.flags.writeable


def test_defaults_check_against_the_current_robot_and_default_column(tmp_path, trajectory):
    loaded = library.load(library.save(trajectory, tmp_path))
    assert_identical(trajectory, loaded)


def test_load_by_name_from_a_directory(tmp_path, trajectory, robot, column):
    library.save(trajectory, tmp_path)
    up = synthetic_trajectory(robot, column, name="up")
    library.save(
        dataclasses.replace(up, metadata=dataclasses.replace(up.metadata, kind="transition_up")),
        tmp_path / "up.npz",
    )
    assert library.available(tmp_path) == ("down", "up")
    assert library.load("up", directory=tmp_path).metadata.kind == "transition_up"
    with pytest.raises(library.TrajectoryNotFoundError, match=r"'left'.*available: down, up"):
        library.load("left", directory=tmp_path)


@pytest.mark.parametrize("name", library.available())
def test_every_committed_trajectory_loads_for_the_default_column(name):
    """Skipped (empty parameter set) until trajopt commits the library files."""
    trajectory = library.load(name)
    assert trajectory.name == name
    assert trajectory.metadata.kind in library.TRAJECTORY_KINDS


def test_names_paths_and_strays(tmp_path, trajectory):
    library.save(trajectory, tmp_path)
    (tmp_path / "README.md").write_text("not a trajectory")
    assert library.available(tmp_path) == ("down",)
    assert library.available(tmp_path / "missing") == ()
    assert library.load(str(tmp_path / "down.npz")).name == "down"
    with pytest.raises(library.TrajectoryNotFoundError, match=r"nowhere\.npz: no such"):
        library.load(tmp_path / "nowhere.npz")
    with pytest.raises(library.TrajectoryNotFoundError, match=r"not a trajectory name"):
        library.load("Down Stairs", directory=tmp_path)
    with pytest.raises(library.TrajectoryNotFoundError, match=r"available: none"):
        library.load("down", directory=tmp_path / "missing")


def save_raw(tmp_path, trajectory, **changes):
    """Write a trajectory with ``changes`` to its arrays/metadata, bypassing save's checks."""
    bad = dataclasses.replace(trajectory, **changes)
    path = tmp_path / f"{trajectory.name}.npz"
    write_unvalidated(bad, path)
    return path


def test_nan_in_q_is_named(tmp_path, trajectory):
    q = trajectory.q.copy()
    q[5, 9] = np.nan
    path = save_raw(tmp_path, trajectory, q=q)
    with pytest.raises(
        InvalidTrajectoryError, match=r"down\.npz: q: non-finite value nan at index \(5, 9\)"
    ):
        library.load(path)


def test_inf_in_tau_is_named(tmp_path, trajectory):
    tau = trajectory.tau.copy()
    tau[0, 0] = -np.inf
    with pytest.raises(InvalidTrajectoryError, match=r"down\.npz: tau: non-finite"):
        library.load(save_raw(tmp_path, trajectory, tau=tau))


@pytest.mark.parametrize(
    ("key", "shape"),
    [
        ("q", lambda a: a[:-1]),
        ("v", lambda a: a[:, :-1]),
        ("tau", lambda a: a[:-2]),
        ("contact_forces", lambda a: a[:, :4]),
    ],
)
def test_inconsistent_shapes_are_named(tmp_path, trajectory, key, shape):
    bad = np.ascontiguousarray(shape(getattr(trajectory, key)))
    path = save_raw(tmp_path, trajectory, **{key: bad})
    with pytest.raises(InvalidTrajectoryError, match=rf"down\.npz: {key}: "):
        library.load(path)


def test_robot_dimensions_from_the_urdf_match_pinocchio(robot):
    from library.robot_dimensions import current_robot_dimensions

    current_hash, dims = current_robot_dimensions()
    assert current_hash == robot.content_hash
    assert dims == (robot.nq, robot.nv, len(robot.actuated_joint_names))


def test_non_increasing_time_grid_is_named(tmp_path, trajectory):
    t = trajectory.t.copy()
    t[7] = t[6]
    with pytest.raises(
        InvalidTrajectoryError, match=r"down\.npz: t: .*not strictly increasing at knot 7"
    ):
        library.load(save_raw(tmp_path, trajectory, t=t))


def test_wrong_hash_is_refused(tmp_path, trajectory, robot):
    meta = dataclasses.replace(trajectory.metadata, robot_hash="0" * 64)
    path = save_raw(tmp_path, trajectory, metadata=meta)
    with pytest.raises(RobotMismatchError, match=r"down\.npz: made for robot description 0000"):
        library.load(path, robot_hash=robot.content_hash)


def test_loading_for_another_robot_is_refused(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    with pytest.raises(RobotMismatchError, match=r"down\.npz: .*this robot is ffff"):
        library.load(path, robot_hash="f" * 64)


@pytest.mark.parametrize("version", [None, 0, 2, "1", True])
def test_wrong_or_missing_schema_version_is_refused(tmp_path, trajectory, version):
    path = library.save(trajectory, tmp_path)
    rewrite_metadata(
        path,
        lambda doc: (
            doc.pop("schema_version") if version is None else doc.update(schema_version=version)
        ),
    )
    expected = "no schema version" if version is None else f"schema version {version!r}"
    with pytest.raises(SchemaVersionError, match=rf"down\.npz: {expected}"):
        library.load(path)


def rewrite_metadata(path, edit) -> None:
    """Edit the JSON document of a file in place (a consistent zip, not a corrupt one)."""
    with np.load(path) as archive:
        members = {k: archive[k] for k in archive.files}
    document = json.loads(members["metadata"].tobytes())
    edit(document)
    members["metadata"] = np.frombuffer(json.dumps(document).encode(), dtype=np.uint8)
    np.savez_compressed(path, **members)


def test_column_mismatch_names_the_field(tmp_path, trajectory, column):
    path = library.save(trajectory, tmp_path)
    taller = dataclasses.replace(column, tray_spacing=0.60, source="tall.toml")
    with pytest.raises(
        ColumnMismatchError,
        match=r"down\.npz: .*tall\.toml: tray_spacing: trajectory made for "
        r"0\.5588 m, column has 0\.6 m",
    ):
        library.load(path, column=taller)


def test_manway_size_mismatch_names_both_fields(tmp_path, trajectory, column):
    path = library.save(trajectory, tmp_path)
    trays = tuple(
        dataclasses.replace(tray, manway=dataclasses.replace(tray.manway, length=0.8, width=0.5))
        for tray in column.trays
    )
    with pytest.raises(ColumnMismatchError, match=r"manway_length: .*; manway_width: "):
        library.load(path, column=dataclasses.replace(column, trays=trays))
    thicker = dataclasses.replace(column, plate_thickness=0.01)
    with pytest.raises(ColumnMismatchError, match=r"plate_thickness: trajectory made for"):
        library.load(path, column=thicker)


def test_column_differing_in_radius_and_manway_placement_loads(tmp_path, trajectory, column):
    path = library.save(trajectory, tmp_path)
    trays = tuple(
        dataclasses.replace(
            tray,
            manway=Manway(
                center_in_tray=(0.05 * (-1) ** tray.index, 0.1),
                yaw=0.3 * tray.index,
                length=tray.manway.length,
                width=tray.manway.width,
            ),
        )
        for tray in column.trays
    )
    other = dataclasses.replace(column, trays=trays, tray_radius=1.2, center=(2.0, -1.0))
    assert other != column
    assert_identical(trajectory, library.load(path, column=other))


def test_truncated_file_is_corrupt(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    data = path.read_bytes()
    for length in (0, 10, len(data) // 2, len(data) - 1):
        path.write_bytes(data[:length])
        with pytest.raises(CorruptFileError, match=r"down\.npz: corrupt or truncated file"):
            library.load(path)


def test_flipped_bytes_in_the_payload_are_corrupt(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    data[len(data) // 3 + 1] ^= 0x55
    path.write_bytes(bytes(data))
    with pytest.raises(CorruptFileError, match=r"down\.npz: corrupt or truncated file"):
        library.load(path)


def test_no_single_byte_flip_goes_unnoticed(tmp_path, trajectory):
    """Every flip either raises a LibraryError or leaves the loaded data unchanged."""
    path = library.save(trajectory, tmp_path)
    original = path.read_bytes()
    rng = np.random.default_rng(0)
    silent = 0
    for position in rng.choice(len(original), size=150, replace=False):
        data = bytearray(original)
        data[position] ^= 1 << int(rng.integers(8))
        path.write_bytes(bytes(data))
        try:
            loaded = library.load(path)
        except LibraryError:
            continue
        assert_identical(trajectory, loaded)  # e.g. a flipped zip timestamp: harmless
        silent += 1
    print(f"{silent} of 150 flips left the data intact")
    assert silent < 15


def test_array_changed_behind_the_checksum_is_corrupt(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    with np.load(path) as archive:
        members = {k: archive[k] for k in archive.files}
    members["v"] = members["v"] + 1e-12  # a consistent zip whose contents were edited
    np.savez_compressed(path, **members)
    with pytest.raises(CorruptFileError, match=r"down\.npz: array 'v' fails its checksum"):
        library.load(path)


def test_not_a_trajectory_file(tmp_path):
    path = tmp_path / "down.npz"
    np.savez(path, t=np.zeros(3))
    with pytest.raises(CorruptFileError, match=r"down\.npz: no 'metadata' entry"):
        library.load(path)
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("readme.txt", "hello")
    with pytest.raises(CorruptFileError, match=r"down\.npz"):
        library.load(path)


def test_renamed_file_is_refused(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    renamed = path.rename(tmp_path / "up.npz")
    with pytest.raises(InvalidTrajectoryError, match=r"up\.npz: holds trajectory 'down'"):
        library.load(renamed)


def test_save_refuses_bad_trajectories_and_names(tmp_path, trajectory):
    q = trajectory.q.copy()
    q[0, 3:7] *= 2.0
    with pytest.raises(InvalidTrajectoryError, match=r"q: base quaternion at knot 0 has norm"):
        library.save(dataclasses.replace(trajectory, q=q), tmp_path)
    with pytest.raises(InvalidTrajectoryError, match=r"must be saved as down\.npz"):
        library.save(trajectory, tmp_path / "other.npz")
    bad_kind = dataclasses.replace(trajectory.metadata, kind="somersault")
    with pytest.raises(InvalidTrajectoryError, match=r"kind 'somersault'"):
        library.save(dataclasses.replace(trajectory, metadata=bad_kind), tmp_path)
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_schedule_must_cover_the_grid(tmp_path, trajectory):
    phases = trajectory.schedule.phases
    gap = library.ContactSchedule(
        phases=(phases[0], dataclasses.replace(phases[1], start=phases[1].start + 0.01), phases[2])
    )
    with pytest.raises(InvalidTrajectoryError, match=r"schedule: phase 1: starts at"):
        library.save(dataclasses.replace(trajectory, schedule=gap), tmp_path)
    short = library.ContactSchedule(phases=phases[:2])
    with pytest.raises(InvalidTrajectoryError, match=r"schedule: last phase ends at"):
        library.load(save_raw(tmp_path, trajectory, schedule=short))


def test_numpy_scalars_in_the_solver_report_round_trip(tmp_path, trajectory):
    solver = dataclasses.replace(
        trajectory.metadata.solver, iterations=np.int64(17), solve_time=np.float64(0.25)
    )
    meta = dataclasses.replace(trajectory.metadata, solver=solver)
    loaded = library.load(library.save(dataclasses.replace(trajectory, metadata=meta), tmp_path))
    assert loaded.metadata.solver.iterations == 17
    assert type(loaded.metadata.solver.iterations) is int


def test_save_creates_a_missing_output_directory(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path / "out" / "lib")
    assert path == tmp_path / "out" / "lib" / "down.npz"
    assert library.available(tmp_path / "out" / "lib") == ("down",)


# ------------------------------------------------------------- the remaining refusals
MISSING_FIELD = object()  # marks a metadata field removed rather than replaced


def _edit_field(document: dict, dotted: str, value: object) -> None:
    """Set (or remove, for MISSING_FIELD) ``document["a"]["b"]`` for ``dotted = "a.b"``."""
    *parents, key = dotted.split(".")
    target = document
    for parent in parents:
        target = target[parent]
    if value is MISSING_FIELD:
        target.pop(key)
    else:
        target[key] = value


@pytest.mark.parametrize(
    ("dotted", "value"),
    [
        ("name", 7),
        ("name", MISSING_FIELD),
        ("kind", None),
        ("robot_hash", ["ab"]),
        ("code_version", 1.5),
        ("created", 20240101),
        ("notes", False),
        ("geometry", "0.5588 m"),
        ("geometry.tray_spacing", "22 in"),
        ("geometry.manway_width", MISSING_FIELD),
        ("solver", []),
        ("solver.status", 0),
        ("solver.iterations", 42.0),
        ("solver.iterations", True),
        ("solver.objective", "1/3"),
        ("solver.max_constraint_violation", None),
        ("solver.solve_time", True),
        ("contact_names", "FL_foot"),
        ("frame", 0),
        ("arrays", []),
    ],
)
def test_a_metadata_field_of_the_wrong_type_is_named(tmp_path, trajectory, dotted, value):
    path = library.save(trajectory, tmp_path)
    rewrite_metadata(path, lambda doc: _edit_field(doc, dotted, value))
    *parents, key = dotted.split(".")
    where = "".join(f"{p}." for p in parents)
    with pytest.raises(CorruptFileError) as error:
        library.load(path)
    message = str(error.value)
    assert message.startswith(f"{path}: metadata field {where}{key!r} missing or not "), message
    shown = None if value is MISSING_FIELD else value
    assert message.endswith(f": {shown!r}"), message


def test_a_file_of_another_format_is_refused(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    rewrite_metadata(path, lambda doc: doc.update(format="some other format"))
    with pytest.raises(CorruptFileError, match=r"down\.npz: not a trajectory file \(format"):
        library.load(path)


def test_other_contact_names_are_refused(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    swapped = [library.CONTACT_NAMES[1], library.CONTACT_NAMES[0], *library.CONTACT_NAMES[2:]]
    rewrite_metadata(path, lambda doc: doc.update(contact_names=swapped))
    with pytest.raises(InvalidTrajectoryError, match=r"down\.npz: contact_names \('FR_foot'"):
        library.load(path)


def test_a_file_in_another_frame_is_refused(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    rewrite_metadata(path, lambda doc: doc.update(frame="world:tray0"))
    with pytest.raises(
        InvalidTrajectoryError, match=r"down\.npz: frame 'world:tray0', expected 'manway'"
    ):
        library.load(path)


def test_save_refuses_a_trajectory_in_another_frame(tmp_path, trajectory):
    with pytest.raises(library.FrameError, match=r"in frame 'world:tray0'.*'manway'"):
        library.save(dataclasses.replace(trajectory, frame="world:tray0"), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_save_refuses_another_schema_version(tmp_path, trajectory):
    meta = dataclasses.replace(trajectory.metadata, schema_version=library.SCHEMA_VERSION + 1)
    with pytest.raises(SchemaVersionError, match=r"down\.npz: metadata says schema version"):
        library.save(dataclasses.replace(trajectory, metadata=meta), tmp_path)
    assert list(tmp_path.iterdir()) == []


def replace_arrays(path, **arrays: np.ndarray) -> None:
    """Replace array members of a file and their recorded dtype, shape and checksum (a
    well-formed file whose contents are wrong, not a corrupt one)."""
    with np.load(path) as archive:
        members = {k: archive[k] for k in archive.files}
    document = json.loads(members["metadata"].tobytes())
    for key, array in arrays.items():
        members[key] = array
        document["arrays"][key] = {
            "dtype": array.dtype.str,
            "shape": list(array.shape),
            "sha256": hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest(),
        }
    members["metadata"] = np.frombuffer(json.dumps(document).encode(), dtype=np.uint8)
    np.savez_compressed(path, **members)


def test_replace_arrays_keeps_a_file_valid(tmp_path, trajectory):
    """The helper below is no refusal by itself: rewriting an array as it was loads."""
    path = library.save(trajectory, tmp_path)
    replace_arrays(path, phase_times=trajectory.schedule.times(), v=trajectory.v.copy())
    assert_identical(trajectory, library.load(path))


@pytest.mark.parametrize(
    ("key", "bad"),
    [
        ("phase_times", lambda times, mask: times.astype(np.float32)),
        ("phase_times", lambda times, mask: np.hstack([times, times[:, :1]])),
        ("phase_times", lambda times, mask: times[:-1]),
        ("phase_times", lambda times, mask: times.ravel()),
        ("phase_contacts", lambda times, mask: mask.astype(np.uint8)),
        ("phase_contacts", lambda times, mask: mask[:, :-1]),
        ("phase_contacts", lambda times, mask: mask[None]),
    ],
)
def test_malformed_phase_arrays_are_named(tmp_path, trajectory, key, bad):
    path = library.save(trajectory, tmp_path)
    times = trajectory.schedule.times()
    mask = trajectory.schedule.active_mask()
    replace_arrays(path, **{key: np.ascontiguousarray(bad(times, mask))})
    with pytest.raises(
        InvalidTrajectoryError, match=r"down\.npz: phase_times .* and phase_contacts .*: expected"
    ):
        library.load(path)


def _with_nan(times: np.ndarray, index: tuple[int, int]) -> np.ndarray:
    out = times.copy()
    out[index] = np.nan
    return out


@pytest.mark.parametrize(
    ("times", "expected"),
    [
        (lambda t: t[:0], r"schedule: no contact phase"),
        (lambda t: _with_nan(t, (1, 1)), r"schedule: phase 1: non-finite time"),
        (lambda t: t[:, ::-1].copy(), r"schedule: phase 0: starts at .* not before its end"),
    ],
)
def test_bad_phase_times_are_named(tmp_path, trajectory, times, expected):
    path = library.save(trajectory, tmp_path)
    new_times = np.ascontiguousarray(times(trajectory.schedule.times()))
    mask = trajectory.schedule.active_mask()[: new_times.shape[0]]
    replace_arrays(path, phase_times=new_times, phase_contacts=np.ascontiguousarray(mask))
    with pytest.raises(InvalidTrajectoryError, match=rf"down\.npz: {expected}"):
        library.load(path)


def test_a_missing_or_extra_array_member_is_corrupt(tmp_path, trajectory):
    path = library.save(trajectory, tmp_path)
    with np.load(path) as archive:
        members = {k: archive[k] for k in archive.files}
    np.savez_compressed(path, **{k: a for k, a in members.items() if k != "tau"})
    with pytest.raises(CorruptFileError, match=r"down\.npz: expected arrays .*file holds"):
        library.load(path)
    np.savez_compressed(path, **members, extra=np.zeros(3))
    with pytest.raises(CorruptFileError, match=r"down\.npz: expected arrays .*'extra'"):
        library.load(path)


@pytest.mark.parametrize("key", ARRAYS)
@pytest.mark.parametrize("dtype", [np.float32, np.int64])
def test_a_knot_array_of_another_dtype_is_named(tmp_path, trajectory, key, dtype):
    bad = getattr(trajectory, key).astype(dtype)
    path = save_raw(tmp_path, trajectory, **{key: bad})
    with pytest.raises(
        InvalidTrajectoryError,
        match=rf"down\.npz: {key}: expected a float64 array, got {np.dtype(dtype).name}",
    ):
        library.load(path)


@pytest.mark.parametrize(
    ("key", "index"),
    [("t", (4,)), ("v", (3, 2)), ("tau", (0, 5)), ("contact_forces", (7, 4, 2))],
)
def test_nan_in_every_knot_array_is_named(tmp_path, trajectory, key, index):
    bad = getattr(trajectory, key).copy()
    bad[index] = np.nan
    path = save_raw(tmp_path, trajectory, **{key: bad})
    where = re.escape(str(index))
    with pytest.raises(
        InvalidTrajectoryError, match=rf"down\.npz: {key}: non-finite value nan at index {where}"
    ):
        library.load(path)


@pytest.mark.parametrize(
    ("key", "reshape"),
    [
        ("t", lambda a: a[:, None]),
        ("q", lambda a: a.ravel()),
        ("contact_forces", lambda a: a.reshape(a.shape[0], -1)),
    ],
)
def test_a_knot_array_with_the_wrong_dimensions_is_named(tmp_path, trajectory, key, reshape):
    path = save_raw(
        tmp_path, trajectory, **{key: np.ascontiguousarray(reshape(getattr(trajectory, key)))}
    )
    with pytest.raises(InvalidTrajectoryError, match=rf"down\.npz: {key}: expected \d dimensions"):
        library.load(path)


def test_too_few_knots_or_base_columns_are_named(tmp_path, trajectory):
    one = {k: getattr(trajectory, k)[:1].copy() for k in ARRAYS}
    with pytest.raises(InvalidTrajectoryError, match=r"down\.npz: t: need at least 2 knots"):
        library.load(save_raw(tmp_path, trajectory, **one))
    meta = dataclasses.replace(trajectory.metadata, robot_hash="0" * 64)
    narrow = save_raw(tmp_path, trajectory, q=trajectory.q[:, :6].copy(), metadata=meta)
    with pytest.raises(InvalidTrajectoryError, match=r"down\.npz: q .* too few columns"):
        library.load(narrow, robot_hash="0" * 64)


def test_a_name_outside_the_pattern_is_refused(tmp_path, trajectory):
    meta = dataclasses.replace(trajectory.metadata, name="Down")
    with pytest.raises(InvalidTrajectoryError, match=r"name 'Down' must match"):
        library.save(dataclasses.replace(trajectory, metadata=meta), tmp_path)
    path = tmp_path / "down.npz"
    write_unvalidated(dataclasses.replace(trajectory, metadata=meta), path)
    with pytest.raises(InvalidTrajectoryError, match=r"down\.npz: name 'Down' must match"):
        library.load(path)


def test_an_unknown_contact_in_the_schedule_is_named(tmp_path, trajectory):
    phases = trajectory.schedule.phases
    odd = dataclasses.replace(phases[1], active=phases[1].active | {"tail"})
    schedule = library.ContactSchedule(phases=(phases[0], odd, phases[2]))
    with pytest.raises(
        InvalidTrajectoryError, match=r"schedule: phase 1: unknown contacts \['tail'\]"
    ):
        library.save(dataclasses.replace(trajectory, schedule=schedule), tmp_path)
