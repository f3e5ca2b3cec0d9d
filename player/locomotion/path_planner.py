r"""``plan_path``: a route between two waypoints that the CBF filter can follow.

A CBF filter only slows what heads into a barrier: a goal behind the manway's ellipse
leaves the base stuck at the ellipse's side (the filter's deadlock), short of the goal.
So the mission plans the path first, on the *visibility graph* of the filter's own safe
set: the nodes are the start, the goal and points on the ellipse's level set
:math:`h_1 = \delta` (slightly outside the filter's ellipse, inside its rim circle), the
edges are the straight segments along which :math:`h_1, h_2 \ge 0` at every sample, and the
shortest path (Dijkstra) is returned as intermediate waypoints. Each leg is then a straight
walk inside the safe set, which the filter passes unchanged (up to its slowing near the
level set). This is the visibility-graph option of the mission issue; the paper's goal
shift would move the goal instead and lose the waypoint.

Pure geometry on the filter's barriers (world x-y [m]); no simulation.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from player.exceptions import PlayerError
from player.safety import ManwayBarrier, RimBarrier


class PathError(PlayerError):
    """No path inside the safe set joins the two points; the message says which."""


@dataclass(frozen=True, slots=True)
class PathPlannerConfig:
    """Resolution of the visibility graph.

    Attributes:
        level: [-] delta, the ellipse nodes lie on h1 = delta (outside the filter's
            ellipse; 0.15 puts them about 4 cm beyond it for the default manway).
        nodes: [-] points on that level set.
        sample_step: [m] a segment is checked every this far.
    """

    level: float = 0.15
    nodes: int = 48
    sample_step: float = 0.01


_TOLERANCE = 1e-6  # [-, m^2] the filter keeps its point at h >= 0 up to rounding


def _safe(point: np.ndarray, manway: ManwayBarrier | None, rim: RimBarrier | None) -> bool:
    return (manway is None or manway.value(point) >= -_TOLERANCE) and (
        rim is None or rim.value(point) >= -_TOLERANCE
    )


def segment_is_safe(
    a: np.ndarray,
    b: np.ndarray,
    manway: ManwayBarrier | None,
    rim: RimBarrier | None,
    step: float = 0.01,
) -> bool:
    """Whether h1, h2 >= 0 at every sample (``step`` [m] apart) of the segment a-b."""
    n = max(int(math.ceil(float(np.hypot(*(b - a))) / step)), 1)
    return all(_safe(a + (b - a) * (k / n), manway, rim) for k in range(n + 1))


def _ellipse_nodes(manway: ManwayBarrier, config: PathPlannerConfig) -> list[np.ndarray]:
    """Points on h1 = level: (p - c)^T A (p - c) = 1 + level."""
    scale = math.sqrt(1.0 + config.level)
    c, s = math.cos(manway.yaw), math.sin(manway.yaw)
    points = []
    for k in range(config.nodes):
        angle = 2.0 * math.pi * k / config.nodes
        u, w = manway.semi_axis_long * math.cos(angle), manway.semi_axis_short * math.sin(angle)
        points.append(manway.center_in_world + scale * np.array([c * u - s * w, s * u + c * w]))
    return points


def plan_path(
    start: np.ndarray,
    goal: np.ndarray,
    manway: ManwayBarrier | None,
    rim: RimBarrier | None,
    config: PathPlannerConfig | None = None,
) -> list[np.ndarray]:
    """The waypoints [m] (2,) after ``start`` up to and including ``goal``: straight if the
    segment lies in the safe set, else the shortest path round the ellipse.

    Raises:
        PathError: the start or the goal is outside the safe set (h1 or h2 < 0), or no
            path in it joins them.
    """
    config = config or PathPlannerConfig()
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    for name, point in (("start", start), ("goal", goal)):
        if not _safe(point, manway, rim):
            h1 = manway.value(point) if manway is not None else math.inf
            h2 = rim.value(point) if rim is not None else math.inf
            raise PathError(
                f"the {name} ({point[0]:.3f}, {point[1]:.3f}) m is outside the safe set "
                f"(h1 = {h1:.3f}, h2 = {h2:.4f}): inside the manway's ellipse or beyond the rim"
            )
    step = config.sample_step
    if segment_is_safe(start, goal, manway, rim, step):
        return [goal]
    if manway is None:
        raise PathError("no straight path inside the rim and no manway to go round")
    nodes = [start, goal] + [p for p in _ellipse_nodes(manway, config) if _safe(p, manway, rim)]
    best = {0: 0.0}
    previous: dict[int, int] = {}
    queue = [(0.0, 0)]
    done: set[int] = set()
    while queue:
        cost, i = heapq.heappop(queue)
        if i in done:
            continue
        done.add(i)
        if i == 1:
            break
        for j in range(len(nodes)):
            if j in done:
                continue
            length = float(np.hypot(*(nodes[j] - nodes[i])))
            if cost + length >= best.get(j, math.inf):
                continue
            if segment_is_safe(nodes[i], nodes[j], manway, rim, step):
                best[j] = cost + length
                previous[j] = i
                heapq.heappush(queue, (cost + length, j))
    if 1 not in done:
        raise PathError(
            f"no path inside the safe set from ({start[0]:.3f}, {start[1]:.3f}) to "
            f"({goal[0]:.3f}, {goal[1]:.3f}) m: the manway's ellipse and the rim leave no "
            "passage"
        )
    path = [1]
    while path[-1] != 0:
        path.append(previous[path[-1]])
    return [nodes[i] for i in reversed(path[:-1])]
