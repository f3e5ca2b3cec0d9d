"""``walk_tray``: find the manway, then walk a tray's route under the perceived barrier.

The part of the mission that runs today (the full state machine is still to come): the
search behaviour finds the manway with the depth camera while the body sweeps its yaw; the
safety filter is rebuilt from the perceived corners; then one walk behaviour per waypoint.
Everything is stepped by the runner, and progress is reported as runner events:

- ``search start``;
- ``manway found`` (``images``, ``length``, ``width`` [m], ``corner_error`` [m]: each true
  corner's distance to its nearest estimate, worst of four);
- ``goal`` (``name``, ``goal`` [m]) and ``reached`` (``name``, ``distance`` [m] of the
  measured base from the goal, ``h1``, ``h2`` of the filter's last tick).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.backends.camera import DepthCamera
from player.behaviours import SearchManway, WalkTo
from player.locomotion import LocomotionStack
from player.mission.manway_search import ManwaySearch
from player.perception import ManwayEstimate
from player.runner import Runner, RunResult


@dataclass(frozen=True, slots=True)
class TrayWalkConfig:
    """Time budgets of the tray walk."""

    time_per_waypoint: float = 90.0  # [s] robot time allowed to reach each waypoint
    search_time: float = 120.0  # [s] robot time allowed to find the manway


@dataclass
class TrayWalkOutcome:
    """How the tray walk went.

    Attributes:
        ok: every part finished done, without a fault.
        reason: why it stopped, if not ok.
        estimate: the perceived manway (None if not found).
        corner_error: [m] worst true corner's distance to its nearest perceived one.
        results: the runner's result of each behaviour, in order.
    """

    ok: bool = False
    reason: str = ""
    estimate: ManwayEstimate | None = None
    corner_error: float = float("nan")
    results: list[RunResult] = field(default_factory=list)


def walk_tray(
    runner: Runner,
    stack: LocomotionStack,
    robot: RobotModel,
    column: ColumnGeometry,
    tray_index: int,
    camera: DepthCamera,
    route: list[np.ndarray],
    config: TrayWalkConfig = TrayWalkConfig(),
) -> TrayWalkOutcome:
    """Search for the manway of ``tray_index``, then walk ``route`` (world x-y [m]).

    The last route point is named the approach point; the others ``waypoint k``.
    """
    outcome = TrayWalkOutcome()
    state = runner.state
    assert state is not None, "reset or adopt the runner first"
    runner.event(state.time, "search start", tray=tray_index)
    search = SearchManway(
        stack,
        ManwaySearch(robot, column, tray_index, camera.intrinsics),
        camera,
        time_budget=config.search_time,
    )
    result = runner.run(search)
    outcome.results.append(result)
    if not result.ok or search.result is None:
        outcome.reason = result.reason
        return outcome
    estimate = outcome.estimate = search.result
    truth = column.manway_vertices_in_world(tray_index)
    gaps = np.linalg.norm(truth[:, None, :] - estimate.vertices_in_world[None, :, :2], axis=2)
    outcome.corner_error = float(gaps.min(axis=1).max())
    stack.walker.filter.set_manway_vertices(estimate.vertices_in_world[:, :2])
    runner.event(
        result.state.time,
        "manway found",
        vertices=estimate.vertices_in_world.ravel(),
        images=search.search.images,
        length=estimate.length,
        width=estimate.width,
        corner_error=outcome.corner_error,
    )
    for index, goal in enumerate(route):
        name = "approach point" if index == len(route) - 1 else f"waypoint {index + 1}"
        runner.event(result.state.time, "goal", name=name, goal=goal)
        result = runner.run(WalkTo(stack, goal, config.time_per_waypoint, label=name))
        outcome.results.append(result)
        if not result.ok:
            outcome.reason = result.reason
            return outcome
        last = stack.walker.last_filter
        runner.event(
            result.state.time,
            "reached",
            name=name,
            distance=float(np.linalg.norm(result.state.q[:2] - goal)),
            h1=float("nan") if last is None else last.h1,
            h2=float("nan") if last is None else last.h2,
        )
    outcome.ok = True
    return outcome
