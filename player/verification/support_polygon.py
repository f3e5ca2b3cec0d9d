r"""The support polygon of a set of contact points and a point's signed distance to it.

The support polygon is the convex hull (x-y) of the load-bearing contact points, built by
Andrew's monotone chain: the points sorted by (x, y), a lower and an upper chain that keep
only left turns. Collinear points are dropped, so fewer than three non-collinear points give
fewer than three vertices: a degenerate polygon that supports nothing.

For a convex polygon with vertices :math:`v_k` (either orientation, :math:`s = \pm 1` the
sign of its area), edges :math:`e_k = v_{k+1} - v_k` and a point :math:`p`, the signed
distance is

.. math::

    d(p) = \begin{cases}
        \min_k s \, \dfrac{e_k \times (p - v_k)}{\|e_k\|} & \text{inside (all terms} \ge 0), \\
        -\min_k \big\| p - v_k - \mathrm{clip}\big(\tfrac{(p - v_k) \cdot e_k}{\|e_k\|^2},
            0, 1\big) e_k \big\| & \text{outside,}
    \end{cases}

the distance to the nearest edge, positive inside, negative outside (and exactly the
Euclidean distance to the boundary either side), :math:`-\infty` for a degenerate polygon.
The support margin of a centre of mass is :math:`d` of its x-y to the support polygon.
"""

from __future__ import annotations

import math

import numpy as np

MIN_AREA = 1e-12  # [m^2] a hull of smaller area is degenerate (its points are collinear)


Vertex = tuple[float, float]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices (V, 2) [m] of the convex hull of ``points`` (N, >= 2) x-y, counter-clockwise.

    z (any columns after the second) is ignored. Duplicate and collinear points are
    dropped: V < 3 when the points are fewer than three or all on one line (V = 0 for none).
    """
    return np.array(_hull(points), dtype=float).reshape(-1, 2)


def signed_distances(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """[m] (N,) signed distance of each of ``points`` (N, >= 2) x-y to ``polygon`` (V, 2).

    ``polygon`` is convex, in either orientation (as :func:`convex_hull` gives it). Positive
    inside (the distance to the nearest edge), zero on the boundary, negative outside (minus
    the distance to the boundary); ``-inf`` for every point when the polygon has fewer than
    three vertices or no area.
    """
    edges = _edges([(float(x), float(y)) for x, y in np.asarray(polygon, dtype=float)[:, :2]])
    p = np.asarray(points, dtype=float)
    return np.array([_signed_distance(float(x), float(y), edges) for x, y in p[:, :2]])


def support_margin(position_com_in_world: np.ndarray, contact_points_in_world: np.ndarray) -> float:
    """[m] signed distance of the CoM's x-y to the hull of the contact points' x-y.

    Args:
        position_com_in_world: (>= 2,) [m] the centre of mass, world frame (z ignored).
        contact_points_in_world: (N, >= 2) [m] the load-bearing contact points (z ignored).

    Returns:
        Positive inside the support polygon, negative outside, ``-inf`` when fewer than
        three non-collinear points support the robot.
    """
    edges = _edges(_hull(contact_points_in_world))
    return _signed_distance(float(position_com_in_world[0]), float(position_com_in_world[1]), edges)


# Python floats below: a handful of points per call, where numpy's per-call cost dominates.
def _hull(points: np.ndarray) -> list[Vertex]:
    """The monotone chain: hull vertices counter-clockwise, collinear ones dropped."""
    array = np.asarray(points, dtype=float)
    if array.size == 0:
        return []
    xy = sorted({(x, y) for x, y in array[:, :2].tolist()})
    if len(xy) < 3:
        return xy

    def chain(ordered: list[Vertex]) -> list[Vertex]:
        kept: list[Vertex] = []
        for px, py in ordered:
            while len(kept) >= 2:
                (ox, oy), (ax, ay) = kept[-2], kept[-1]
                if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0.0:  # a left turn
                    break
                kept.pop()
            kept.append((px, py))
        return kept

    return chain(xy)[:-1] + chain(xy[::-1])[:-1]


Edge = tuple[float, float, float, float, float, float]  # x0, y0, ex, ey, |e|^2, |e|


def _edges(vertices: list[Vertex]) -> list[Edge]:
    """Each edge from its start vertex, oriented counter-clockwise; [] if degenerate."""
    n = len(vertices)
    if n < 3:
        return []
    twice_area = sum(
        vertices[k][0] * vertices[(k + 1) % n][1] - vertices[(k + 1) % n][0] * vertices[k][1]
        for k in range(n)
    )
    if abs(twice_area) < 2.0 * MIN_AREA:
        return []
    if twice_area < 0.0:
        vertices = vertices[::-1]
    edges = []
    for k in range(n):
        (x0, y0), (x1, y1) = vertices[k], vertices[(k + 1) % n]
        ex, ey = x1 - x0, y1 - y0
        squared = ex * ex + ey * ey
        if squared > 0.0:  # a repeated vertex makes no edge
            edges.append((x0, y0, ex, ey, squared, math.sqrt(squared)))
    return edges


def _signed_distance(px: float, py: float, edges: list[Edge]) -> float:
    if not edges:
        return -math.inf
    to_lines, to_boundary = math.inf, math.inf
    for x0, y0, ex, ey, squared, length in edges:
        rx, ry = px - x0, py - y0
        to_lines = min(to_lines, (ex * ry - ey * rx) / length)  # positive left of the edge
        s = min(max((rx * ex + ry * ey) / squared, 0.0), 1.0)
        to_boundary = min(to_boundary, math.hypot(rx - s * ex, ry - s * ey))
    return to_lines if to_lines >= 0.0 else -to_boundary
