"""Geometry of the distillation column: trays, manways, studs, friction.

Frames: the world frame has z up; the column axis is vertical through ``center``. Tray 0
is the top tray. Each manway has its own frame (origin at the hole's centre on the top
surface of its plate, x along the long side, z up), in which the transition trajectories
are written.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from models.exceptions import ColumnConfigError
from models.units import INCH, parse_angle, parse_length

DEFAULT_COLUMN_FILE = Path(__file__).parent / "columns" / "default.toml"


@dataclass(frozen=True, slots=True)
class Manway:
    """A rectangular hole in a tray plate.

    Attributes:
        center_in_tray: [m] centre of the hole relative to the tray centre, world x-y axes.
        yaw: [rad] angle from the world x axis to the hole's long side.
        length: [m] long side, the paper's L_l.
        width: [m] short side, the paper's L_s.
    """

    center_in_tray: tuple[float, float]
    yaw: float
    length: float = 27.5 * INCH
    width: float = 15.0 * INCH

    def vertices_in_tray(self) -> np.ndarray:
        """Return the four corners (4, 2) [m] relative to the tray centre, counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rotation = np.array([[c, -s], [s, c]])
        half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [self.length / 2, self.width / 2]
        return half @ rotation.T + np.asarray(self.center_in_tray)


@dataclass(frozen=True, slots=True)
class Tray:
    """One tray plate.

    Attributes:
        index: 0 for the top tray, increasing downwards.
        height: [m] world z of the plate's top surface.
        manway: the plate's hole.
        studs: [m] stud centres relative to the tray centre (world x-y axes).
    """

    index: int
    height: float
    manway: Manway
    studs: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class ColumnGeometry:
    """The whole column, in SI units.

    Attributes:
        trays: the trays, top first.
        tray_spacing: [m] vertical distance between the top surfaces of adjacent trays.
        tray_radius: [m] radius of each plate, the paper's r_p.
        plate_thickness: [m] plate thickness.
        friction: [-] Coulomb friction coefficient between feet or wheel and plate.
        center: [m] world x-y of the column axis.
        stud_radius: [m] radius of the studs that mark each tray.
        stud_height: [m] height of the studs above the plate.
        robot_start: (x [m], y [m], yaw [rad]) of the robot base on the top tray, world.
        source: the file this geometry was read from, for error messages.
    """

    trays: tuple[Tray, ...]
    tray_spacing: float = 22.0 * INCH
    tray_radius: float = 35.0 * INCH
    plate_thickness: float = 0.25 * INCH
    friction: float = 0.4
    center: tuple[float, float] = (0.0, 0.0)
    stud_radius: float = 0.5 * INCH
    stud_height: float = 0.25 * INCH
    robot_start: tuple[float, float, float] = (-18.0 * INCH, 0.0, 0.0)
    source: str = field(default="<code>", compare=False)

    @property
    def n_trays(self) -> int:
        """Number of trays."""
        return len(self.trays)

    def tray_center_in_world(self, index: int) -> np.ndarray:
        """World position (3,) [m] of the centre of tray ``index``'s top surface."""
        return np.array([self.center[0], self.center[1], self.trays[index].height])

    def manway_center_in_world(self, index: int) -> np.ndarray:
        """World position (3,) [m] of the centre of tray ``index``'s manway, on the top surface."""
        tray = self.trays[index]
        xy = np.asarray(self.center) + np.asarray(tray.manway.center_in_tray)
        return np.array([xy[0], xy[1], tray.height])

    def manway_vertices_in_world(self, index: int) -> np.ndarray:
        """World x-y (4, 2) [m] of tray ``index``'s manway corners, counter-clockwise."""
        return self.trays[index].manway.vertices_in_tray() + np.asarray(self.center)

    def transform_manway_to_world(self, index: int) -> np.ndarray:
        """Homogeneous transform (4, 4) from tray ``index``'s manway frame to the world."""
        yaw = self.trays[index].manway.yaw
        c, s = math.cos(yaw), math.sin(yaw)
        transform = np.eye(4)
        transform[:2, :2] = [[c, -s], [s, c]]
        transform[:3, 3] = self.manway_center_in_world(index)
        return transform

    def is_on_plate(self, index: int, xy: np.ndarray, margin: float = 0.0) -> bool:
        """Whether world point ``xy`` [m] lies on tray ``index``'s plate.

        ``margin`` [m] shrinks the plate: the point must be at least that far from the
        rim and from the manway's edges.
        """
        p = np.asarray(xy, dtype=float) - np.asarray(self.center)
        if np.hypot(*p) > self.tray_radius - margin:
            return False
        return self.distance_outside_manway(index, xy) >= margin

    def distance_outside_manway(self, index: int, xy: np.ndarray) -> float:
        """[m] how far world point ``xy`` lies outside tray ``index``'s manway rectangle,
        along its long or short axis, whichever is larger (negative inside the hole)."""
        manway = self.trays[index].manway
        c, s = math.cos(manway.yaw), math.sin(manway.yaw)
        d = np.asarray(xy, dtype=float) - self.manway_center_in_world(index)[:2]
        along, across = c * d[0] + s * d[1], -s * d[0] + c * d[1]
        return max(abs(along) - manway.length / 2, abs(across) - manway.width / 2)

    def transition_geometry(self) -> dict[str, float]:
        """The numbers a tray-to-tray transition depends on [m], for stamping trajectories.

        A column that matches these (any tray radius or manway placement) can reuse the
        same transition trajectories, which are written in the manway frame.
        """
        manway = self.trays[0].manway
        return {
            "tray_spacing": self.tray_spacing,
            "plate_thickness": self.plate_thickness,
            "manway_length": manway.length,
            "manway_width": manway.width,
        }


# ----------------------------------------------------------------------------- loading

_TOP_KEYS = {f.name for f in fields(ColumnGeometry)} - {"trays", "source"} | {"n_trays", "trays"}
_TRAY_KEYS = {"manway_center", "manway_yaw", "manway_length", "manway_width", "studs"}
_ROBOT_CLEARANCE = 0.30  # [m] radius of the robot's footprint checked at the start pose


def load_column(path: str | Path = DEFAULT_COLUMN_FILE) -> ColumnGeometry:
    """Read and validate a column description (TOML).

    Lengths may be numbers in metres or strings with a unit (``"22 in"``); angles numbers
    in radians or strings (``"90 deg"``).

    Args:
        path: The TOML file; defaults to ``models/columns/default.toml``.

    Returns:
        The validated geometry.

    Raises:
        ColumnConfigError: The file is missing, unreadable or invalid; the message names
            the file and the offending field.
    """
    path = Path(path)
    try:
        with path.open("rb") as stream:
            raw = tomllib.load(stream)
    except FileNotFoundError:
        raise ColumnConfigError(f"{path}: no such column file") from None
    except tomllib.TOMLDecodeError as error:
        raise ColumnConfigError(f"{path}: not valid TOML: {error}") from None
    return column_from_dict(raw, source=str(path))


def column_from_dict(raw: dict, source: str = "<dict>") -> ColumnGeometry:
    """Validate a parsed column description; see :func:`load_column`."""

    def fail(where: str, message: str) -> ColumnConfigError:
        return ColumnConfigError(f"{source}: {where}: {message}")

    def length(where: str, value: object, positive: bool = True) -> float:
        try:
            result = parse_length(value)
        except ValueError as error:
            raise fail(where, str(error)) from None
        if positive and result <= 0.0:
            raise fail(where, f"must be positive, got {result} m")
        return result

    def angle(where: str, value: object) -> float:
        try:
            return parse_angle(value)
        except ValueError as error:
            raise fail(where, str(error)) from None

    def point(where: str, value: object) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise fail(where, f"expected [x, y], got {value!r}")
        return (length(where, value[0], False), length(where, value[1], False))

    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise fail(sorted(unknown)[0], f"unknown key (known: {sorted(_TOP_KEYS)})")
    defaults = ColumnGeometry(trays=())
    spacing = length("tray_spacing", raw.get("tray_spacing", defaults.tray_spacing))
    radius = length("tray_radius", raw.get("tray_radius", defaults.tray_radius))
    thickness = length("plate_thickness", raw.get("plate_thickness", defaults.plate_thickness))
    if thickness >= spacing:
        raise fail("plate_thickness", "must be smaller than tray_spacing")
    friction = raw.get("friction", defaults.friction)
    if (
        isinstance(friction, bool)
        or not isinstance(friction, int | float)
        or not (0.0 < friction <= 2.0)
    ):
        raise fail("friction", f"must be a number in (0, 2], got {friction!r}")
    center = point("center", raw.get("center", list(defaults.center)))
    stud_radius = length("stud_radius", raw.get("stud_radius", defaults.stud_radius))
    stud_height = length("stud_height", raw.get("stud_height", defaults.stud_height))

    raw_trays = raw.get("trays")
    if not isinstance(raw_trays, list) or not raw_trays:
        raise fail("trays", "expected at least one [[trays]] table")
    if "n_trays" in raw and raw["n_trays"] != len(raw_trays):
        raise fail("n_trays", f"is {raw['n_trays']} but {len(raw_trays)} [[trays]] are given")
    trays = []
    for index, raw_tray in enumerate(raw_trays):
        where = f"trays[{index}]"
        if not isinstance(raw_tray, dict):
            raise fail(where, "expected a table")
        unknown = set(raw_tray) - _TRAY_KEYS
        if unknown:
            key = sorted(unknown)[0]
            raise fail(f"{where}.{key}", f"unknown key (known: {sorted(_TRAY_KEYS)})")
        if "manway_center" not in raw_tray:
            raise fail(f"{where}.manway_center", "missing")
        manway = Manway(
            center_in_tray=point(f"{where}.manway_center", raw_tray["manway_center"]),
            yaw=angle(f"{where}.manway_yaw", raw_tray.get("manway_yaw", 0.0)),
            length=length(f"{where}.manway_length", raw_tray.get("manway_length", 27.5 * INCH)),
            width=length(f"{where}.manway_width", raw_tray.get("manway_width", 15.0 * INCH)),
        )
        if manway.width > manway.length:
            raise fail(f"{where}.manway_width", "must not exceed manway_length (the long side)")
        corners = manway.vertices_in_tray()
        worst = float(np.max(np.hypot(corners[:, 0], corners[:, 1])))
        if worst >= radius:
            raise fail(
                f"{where}.manway_center",
                f"the manway leaves the plate: a corner is {worst:.3f} m from the tray "
                f"centre, the plate radius is {radius:.3f} m",
            )
        raw_studs = raw_tray.get("studs", [])
        if not isinstance(raw_studs, list):
            raise fail(f"{where}.studs", "expected a list of [x, y]")
        studs = tuple(point(f"{where}.studs[{k}]", s) for k, s in enumerate(raw_studs))
        for k, stud in enumerate(studs):
            if np.hypot(*stud) > radius - stud_radius:
                raise fail(f"{where}.studs[{k}]", "lies off the plate")
        height = (len(raw_trays) - 1 - index) * spacing
        trays.append(Tray(index=index, height=height, manway=manway, studs=studs))
    patterns = [frozenset(t.studs) for t in trays]
    for index, pattern in enumerate(patterns):
        if pattern in patterns[:index]:
            raise fail(f"trays[{index}].studs", "each tray needs a distinct stud pattern")

    raw_start = raw.get("robot_start")
    if raw_start is None:
        start = defaults.robot_start
    else:
        if not isinstance(raw_start, list) or len(raw_start) != 3:
            raise fail("robot_start", f"expected [x, y, yaw], got {raw_start!r}")
        start = (
            length("robot_start[0]", raw_start[0], False),
            length("robot_start[1]", raw_start[1], False),
            angle("robot_start[2]", raw_start[2]),
        )
    column = ColumnGeometry(
        trays=tuple(trays),
        tray_spacing=spacing,
        tray_radius=radius,
        plate_thickness=thickness,
        friction=float(friction),
        center=center,
        stud_radius=stud_radius,
        stud_height=stud_height,
        robot_start=start,
        source=source,
    )
    start_xy = np.asarray(center) + np.asarray(start[:2])
    if not column.is_on_plate(0, start_xy, margin=_ROBOT_CLEARANCE):
        raise fail(
            "robot_start",
            f"the robot's footprint ({_ROBOT_CLEARANCE} m around the base) must lie on the "
            "top plate, clear of the rim and the manway",
        )
    return column


def default_column() -> ColumnGeometry:
    """The column of ``models/columns/default.toml`` (the paper's test column)."""
    return load_column(DEFAULT_COLUMN_FILE)
