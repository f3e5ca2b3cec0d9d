r"""``SupportTriangle``: the support polygon of a quasi-static swing and its safe core.

With three stance feet :math:`f_1, f_2, f_3` (world x-y) and side lengths
:math:`\ell_i = \|f_{i+1} - f_{i+2}\|` (the side opposite :math:`f_i`), the incentre and
inradius are

.. math::

    c = \frac{\sum_i \ell_i f_i}{\sum_i \ell_i}, \qquad r = \frac{2\,\text{area}}{\sum_i \ell_i}.

The triangle shrunk by a margin :math:`m` (every point at least :math:`m` from every
side) is its homothety about :math:`c` with ratio :math:`(r - m)/r`, empty when
:math:`m \ge r`. The body-shift target is the point of the shrunk triangle nearest to a
preferred point (the base's predicted position), so the CoM keeps at least :math:`m` of
stability margin while the fourth foot swings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from player.gait.point import Point


@dataclass(frozen=True, slots=True)
class SupportTriangle:
    """Triangle of the three stance feet.

    Attributes:
        vertices_in_world: [m] (3, 2) stance feet x-y, any order.
    """

    vertices_in_world: np.ndarray

    def _corners(self) -> tuple[tuple[float, float], ...]:
        v = self.vertices_in_world
        return tuple((float(v[i, 0]), float(v[i, 1])) for i in range(3))

    @property
    def incentre(self) -> np.ndarray:
        """[m] (2,) centre of the inscribed circle."""
        (ax, ay), (bx, by), (cx, cy) = self._corners()
        la, lb, lc = (
            math.hypot(cx - bx, cy - by),
            math.hypot(ax - cx, ay - cy),
            math.hypot(bx - ax, by - ay),
        )
        total = la + lb + lc
        if total <= 0.0:
            return np.array([ax, ay])
        return np.array(
            [(la * ax + lb * bx + lc * cx) / total, (la * ay + lb * by + lc * cy) / total]
        )

    @property
    def inradius(self) -> float:
        """[m] radius of the inscribed circle (0 for a degenerate triangle)."""
        (ax, ay), (bx, by), (cx, cy) = self._corners()
        area = 0.5 * abs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
        perimeter = (
            math.hypot(cx - bx, cy - by)
            + math.hypot(ax - cx, ay - cy)
            + math.hypot(bx - ax, by - ay)
        )
        return 2.0 * area / perimeter if perimeter > 0.0 else 0.0

    def signed_distances(self, position_in_world: Point) -> np.ndarray:
        """[m] (3,) distance of a point to each side's line, positive inside."""
        corners = self._corners()
        (ax, ay), (bx, by), (cx, cy) = corners
        orientation = math.copysign(1.0, (bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
        px, py = float(position_in_world[0]), float(position_in_world[1])
        out = np.empty(3)
        for i in range(3):
            (x0, y0), (x1, y1) = corners[i], corners[(i + 1) % 3]
            length = math.hypot(x1 - x0, y1 - y0)
            cross = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)
            out[i] = orientation * cross / length if length > 0.0 else -math.inf
        return out

    def stability_margin(self, position_in_world: Point) -> float:
        """[m] distance from a point to the nearest side, negative outside."""
        return float(self.signed_distances(position_in_world).min())

    def shrunk(self, margin: float) -> SupportTriangle | None:
        """The triangle shrunk by ``margin`` [m], or None if nothing is left."""
        r = self.inradius
        if margin >= r:
            return None
        c = self.incentre
        return SupportTriangle(c + (self.vertices_in_world - c) * ((r - margin) / r))

    def nearest_point(self, position_in_world: np.ndarray) -> np.ndarray:
        """[m] (2,) point of the (closed) triangle nearest to a point."""
        px, py = float(position_in_world[0]), float(position_in_world[1])
        if self.stability_margin((px, py)) >= 0.0:
            return np.array([px, py])
        corners = self._corners()
        best, best_distance = corners[0], math.inf
        for i in range(3):
            (x0, y0), (x1, y1) = corners[i], corners[(i + 1) % 3]
            ex, ey = x1 - x0, y1 - y0
            t = ((px - x0) * ex + (py - y0) * ey) / max(ex * ex + ey * ey, 1e-300)
            t = min(max(t, 0.0), 1.0)
            qx, qy = x0 + t * ex, y0 + t * ey
            distance = math.hypot(qx - px, qy - py)
            if distance < best_distance:
                best, best_distance = (qx, qy), distance
        return np.array(best)
