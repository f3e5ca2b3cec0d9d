"""Missions as data: the TOML mission file, validated on load.

A mission names the column, the trays to inspect in order (consecutive trays, all down or
all up the column), each tray's inspection waypoints, the safe location on the last tray,
the start pose and the parameters it overrides. Every error names the file and the field.

Points are written in a tray's *work frame*: the origin at the manway's centre, x across
the hole's long side toward the tray centre's side (where the robot works from), y along
the long side (z x x), z up. It follows the manway wherever the column places or turns it,
and on alternating trays it is the same frame turned by pi about the column axis::

    column = "../models/columns/default.toml"   # relative to the mission file
    direction = "down"
    start_pose = ["-22 in", "0 in", "0 deg"]    # base x, y, yaw on the first tray (world)
    safe_location = [0.80, 0.0]                 # [m] work frame of the last tray

    [[inspect]]
    tray = 0
    waypoints = [[0.554, -0.35], [0.32, -0.55]] # [m] work frame of tray 0

    [parameters]
    time_per_waypoint = 90.0

Lengths may carry a unit (``"22 in"``), angles too (``"90 deg"``), as in the column file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from models.column import ColumnGeometry
from models.units import parse_angle, parse_length
from player.exceptions import PlayerError

MISSIONS_DIR = Path(__file__).resolve().parents[2] / "missions"
DEFAULT_MISSION_FILE = MISSIONS_DIR / "default.toml"
DIRECTIONS = ("down", "up")


class MissionConfigError(PlayerError, ValueError):
    """A mission file is missing or invalid; the message names the file and the field."""


@dataclass(frozen=True, slots=True)
class MissionParameters:
    """What a mission file may override (``[parameters]``); time budgets are robot time.

    Attributes:
        time_per_waypoint: [s] budget of each walk to a waypoint.
        search_time: [s] budget of one search (sweeps until the manway is found).
        search_distance: [m] the search pose stands this far from the manway's centre.
        approach_distance: [m] the go-to-manway waypoint lies this far from the
            transition-ready spot (behind it where the safe set allows).
        turn_time: [s] budget of a walk that also turns the heading round.
        playback_margin: [s] a playback's budget is its duration plus this.
        start_retries: [-] refused starts that send the mission back to go-to-manway.
        ready_tolerance: [m] the base at the transition-ready spot within this of the first
            knot, else the start is refused (the playback's own bound is wider).
        ready_heading_tolerance: [rad] ... and its heading within this.
        halt_time: [s] the Halt state holds (or damps) this long before the run ends.
        fall_tilt: [rad] measured roll or pitch beyond this is a fall.
        fall_height: [m] a base lower than this above the plate it stands on is a fall.
    """

    time_per_waypoint: float = 90.0
    search_time: float = 60.0
    search_distance: float = 0.80
    approach_distance: float = 0.34
    turn_time: float = 120.0
    playback_margin: float = 10.0
    start_retries: int = 2
    ready_tolerance: float = 0.01
    ready_heading_tolerance: float = 0.035  # 2 deg
    halt_time: float = 2.0
    fall_tilt: float = 0.6
    fall_height: float = 0.12


@dataclass(frozen=True, slots=True)
class TrayInspection:
    """One tray to inspect.

    Attributes:
        tray: its index (0 is the top tray).
        waypoints: [m] (n, 2) the inspection waypoints in the tray's work frame.
    """

    tray: int
    waypoints: np.ndarray


@dataclass(frozen=True, slots=True)
class Mission:
    """A validated mission.

    Attributes:
        source: the file it was read from.
        column_file: the column it runs in (resolved against the mission file's folder).
        direction: ``"down"`` or ``"up"``: the way through the column.
        inspections: the trays in the order inspected.
        start_pose: (x [m], y [m], yaw [rad]) world, on the first tray; None: the column's
            ``robot_start`` (for the top tray) or the search pose.
        safe_location: [m] (2,) the end of the mission, in the last tray's work frame.
        parameters: the budgets and bounds.
    """

    source: str
    column_file: Path
    direction: str
    inspections: tuple[TrayInspection, ...]
    start_pose: tuple[float, float, float] | None
    safe_location: np.ndarray
    parameters: MissionParameters = field(default_factory=MissionParameters)

    @property
    def trays(self) -> list[int]:
        """The trays, in the order visited."""
        return [inspection.tray for inspection in self.inspections]

    def crossings(self) -> list[tuple[str, int]]:
        """(direction, manway tray) of each tray-to-tray transition, in order: down from
        tray k passes tray k's manway, up from tray k+1 passes tray k's."""
        trays = self.trays
        return [
            (self.direction, a if self.direction == "down" else b)
            for a, b in zip(trays, trays[1:], strict=False)
        ]


_KEYS = {"column", "direction", "inspect", "start_pose", "safe_location", "parameters"}


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file.

    Raises:
        MissionConfigError: the file is missing, not TOML, or a field is invalid.
    """
    path = Path(path)
    try:
        with path.open("rb") as stream:
            raw = tomllib.load(stream)
    except FileNotFoundError:
        raise MissionConfigError(f"{path}: no such mission file") from None
    except tomllib.TOMLDecodeError as error:
        raise MissionConfigError(f"{path}: not valid TOML: {error}") from None
    return mission_from_dict(raw, path)


def mission_from_dict(raw: dict, path: Path) -> Mission:
    """Validate a parsed mission file (``path`` names it in errors and anchors ``column``)."""

    def fail(where: str, message: str) -> MissionConfigError:
        return MissionConfigError(f"{path}: {where}: {message}")

    def point(where: str, value: object) -> np.ndarray:
        if not isinstance(value, list) or len(value) != 2:
            raise fail(where, f"expected [x, y], got {value!r}")
        try:
            return np.array([parse_length(v) for v in value])
        except ValueError as error:
            raise fail(where, str(error)) from None

    unknown = sorted(set(raw) - _KEYS)
    if unknown:
        raise fail(unknown[0], f"unknown field (expected one of {sorted(_KEYS)})")
    if not isinstance(raw.get("column"), str):
        raise fail("column", "expected the column file's path, a string")
    column_file = (path.parent / raw["column"]).resolve()
    direction = raw.get("direction", "down")
    if direction not in DIRECTIONS:
        raise fail("direction", f"expected 'down' or 'up', got {direction!r}")

    inspect = raw.get("inspect")
    if not isinstance(inspect, list) or not inspect:
        raise fail("inspect", "expected one or more [[inspect]] tables")
    inspections = []
    for k, table in enumerate(inspect):
        where = f"inspect[{k}]"
        if not isinstance(table, dict):
            raise fail(where, "expected a table with tray and waypoints")
        extra = sorted(set(table) - {"tray", "waypoints"})
        if extra:
            raise fail(f"{where}.{extra[0]}", "unknown field (expected tray, waypoints)")
        tray = table.get("tray")
        if isinstance(tray, bool) or not isinstance(tray, int) or tray < 0:
            raise fail(f"{where}.tray", f"expected a tray index >= 0, got {tray!r}")
        waypoints = table.get("waypoints", [])
        if not isinstance(waypoints, list):
            raise fail(f"{where}.waypoints", "expected a list of [x, y]")
        points = [point(f"{where}.waypoints[{i}]", w) for i, w in enumerate(waypoints)]
        inspections.append(TrayInspection(tray, np.array(points).reshape(-1, 2)))
    step = 1 if direction == "down" else -1
    for k in range(1, len(inspections)):
        before, tray = inspections[k - 1].tray, inspections[k].tray
        if tray != before + step:
            raise fail(
                f"inspect[{k}].tray",
                f"tray {tray} after tray {before}: going {direction} the next tray is "
                f"{before + step}",
            )

    start_pose = None
    if "start_pose" in raw:
        value = raw["start_pose"]
        if not isinstance(value, list) or len(value) != 3:
            raise fail("start_pose", f"expected [x, y, yaw], got {value!r}")
        try:
            start_pose = (parse_length(value[0]), parse_length(value[1]), parse_angle(value[2]))
        except ValueError as error:
            raise fail("start_pose", str(error)) from None
    if "safe_location" not in raw:
        raise fail("safe_location", "missing: where the mission ends, [x, y] m (work frame)")
    safe = point("safe_location", raw["safe_location"])

    parameters = MissionParameters()
    given = raw.get("parameters", {})
    if not isinstance(given, dict):
        raise fail("parameters", "expected a table")
    names = {f.name: f for f in fields(MissionParameters)}
    for key, value in given.items():
        if key not in names:
            raise fail(f"parameters.{key}", f"unknown parameter (expected one of {sorted(names)})")
        default = getattr(parameters, key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise fail(f"parameters.{key}", f"expected a number, got {value!r}")
        if isinstance(default, int) and not isinstance(value, int):
            raise fail(f"parameters.{key}", f"expected a whole number, got {value!r}")
        if not math.isfinite(value) or value < 0:
            raise fail(f"parameters.{key}", f"expected a finite number >= 0, got {value!r}")
        parameters = replace(parameters, **{key: type(default)(value)})
    return Mission(
        source=str(path),
        column_file=column_file,
        direction=direction,
        inspections=tuple(inspections),
        start_pose=start_pose,
        safe_location=safe,
        parameters=parameters,
    )


def check_mission_in_column(mission: Mission, column: ColumnGeometry) -> None:
    """Raise MissionConfigError, naming the field, if the mission does not fit ``column``:
    a tray it does not have, or a waypoint or safe location off the tray's plate."""
    for k, inspection in enumerate(mission.inspections):
        if inspection.tray >= column.n_trays:
            raise MissionConfigError(
                f"{mission.source}: inspect[{k}].tray: {inspection.tray}: {column.source} "
                f"has trays 0..{column.n_trays - 1}"
            )
    for k, inspection in enumerate(mission.inspections):
        for i, local in enumerate(inspection.waypoints):
            xy = work_frame_to_world(column, inspection.tray, local)
            if not column.is_on_plate(inspection.tray, xy):
                raise MissionConfigError(
                    f"{mission.source}: inspect[{k}].waypoints[{i}]: {local.tolist()} is at "
                    f"world ({xy[0]:.3f}, {xy[1]:.3f}) m, off the plate of tray "
                    f"{inspection.tray} (in its hole or beyond its rim)"
                )
    last = mission.inspections[-1].tray
    xy = work_frame_to_world(column, last, mission.safe_location)
    if not column.is_on_plate(last, xy):
        raise MissionConfigError(
            f"{mission.source}: safe_location: {mission.safe_location.tolist()} is at world "
            f"({xy[0]:.3f}, {xy[1]:.3f}) m, off the plate of tray {last}"
        )


def check_route(mission: Mission, column: ColumnGeometry) -> None:
    """Raise MissionConfigError, naming the field, if a waypoint (or the safe location)
    lies outside the walker's safe set on its tray (inside the filter's manway ellipse or
    beyond its rim circle), or if the safe set does not join it to the one before (the
    first to the tray's search pose)."""
    from player.locomotion.path_planner import PathError, plan_path
    from player.locomotion.stack import tray_filter
    from player.mission.poses import search_pose

    for k, inspection in enumerate(mission.inspections):
        barriers = tray_filter(column, inspection.tray, 1e-3)
        points = [(f"inspect[{k}].waypoints[{i}]", local) for i, local in
                  enumerate(inspection.waypoints)]  # fmt: skip
        if k == len(mission.inspections) - 1:
            points.append(("safe_location", mission.safe_location))
        try:  # the route starts where the robot searches
            previous, _ = search_pose(
                column, inspection.tray, mission.parameters.search_distance, barriers
            )
        except ValueError as error:
            raise MissionConfigError(f"{mission.source}: inspect[{k}].tray: {error}") from None
        for field_name, local in points:
            xy = work_frame_to_world(column, inspection.tray, local)
            where = (
                f"{mission.source}: {field_name}: {local.tolist()} (world {xy[0]:.3f}, "
                f"{xy[1]:.3f} m, tray {inspection.tray})"
            )
            h1 = barriers.manway.value(xy) if barriers.manway is not None else math.inf
            h2 = barriers.rim.value(xy) if barriers.rim is not None else math.inf
            if min(h1, h2) < 0.0:
                raise MissionConfigError(
                    f"{where} is outside the walker's safe set (h1 = {h1:.3f}, h2 = {h2:.4f}: "
                    "inside the filter's manway ellipse or beyond its rim circle)"
                )
            if previous is not None:
                try:
                    plan_path(previous, xy, barriers.manway, barriers.rim)
                except PathError as error:
                    raise MissionConfigError(
                        f"{where}: not reachable from the point before: {error}"
                    ) from None
            previous = xy


def work_frame(column: ColumnGeometry, tray: int) -> tuple[np.ndarray, np.ndarray]:
    """Tray ``tray``'s work frame: its origin [m] (2,) and its rotation (2, 2) to the
    world (columns: x across the long side toward the tray centre's side, y along it)."""
    manway = column.trays[tray].manway
    origin = column.manway_center_in_world(tray)[:2]
    along = np.array([math.cos(manway.yaw), math.sin(manway.yaw)])
    across = np.array([along[1], -along[0]])  # the long side turned by -pi/2
    if across @ (np.asarray(column.center, dtype=float) - origin) < 0.0:
        across = -across
    rotation = np.column_stack([across, [-across[1], across[0]]])
    return origin, rotation


def work_frame_to_world(column: ColumnGeometry, tray: int, point: np.ndarray) -> np.ndarray:
    """[m] (2,) world x-y of ``point`` (2,) given in tray ``tray``'s work frame."""
    origin, rotation = work_frame(column, tray)
    return origin + rotation @ np.asarray(point, dtype=float)


def work_frame_yaw(column: ColumnGeometry, tray: int) -> float:
    """[rad] world heading of the work frame's x axis (the robot facing the manway from its
    work side has this heading plus pi)."""
    _, rotation = work_frame(column, tray)
    return math.atan2(rotation[1, 0], rotation[0, 0])
