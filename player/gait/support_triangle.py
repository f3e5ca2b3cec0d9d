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


@dataclass(frozen=True, slots=True)
class SupportTriangle:
    """Triangle of the three stance feet.

    Attributes:
        vertices_in_world: [m] (3, 2) stance feet x-y, any order.
    """

    vertices_in_world: np.ndarray

    @property
    def incentre(self) -> np.ndarray:
        """[m] (2,) centre of the inscribed circle."""
        v = self.vertices_in_world
        sides = np.array([np.linalg.norm(v[(i + 1) % 3] - v[(i + 2) % 3]) for i in range(3)])
        total = sides.sum()
        if total <= 0.0:
            return v.mean(axis=0)
        return sides @ v / total

    @property
    def inradius(self) -> float:
        """[m] radius of the inscribed circle (0 for a degenerate triangle)."""
        v = self.vertices_in_world
        e1, e2 = v[1] - v[0], v[2] - v[0]
        area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
        perimeter = sum(np.linalg.norm(v[(i + 1) % 3] - v[i]) for i in range(3))
        return 2.0 * area / perimeter if perimeter > 0.0 else 0.0

    def signed_distances(self, position_in_world: np.ndarray) -> np.ndarray:
        """[m] (3,) distance of a point to each side's line, positive inside."""
        v = self.vertices_in_world
        p = np.asarray(position_in_world, dtype=float)
        e1, e2 = v[1] - v[0], v[2] - v[0]
        orientation = math.copysign(1.0, e1[0] * e2[1] - e1[1] * e2[0])
        out = np.empty(3)
        for i in range(3):
            a, b = v[i], v[(i + 1) % 3]
            edge = b - a
            length = float(np.hypot(*edge))
            cross = edge[0] * (p[1] - a[1]) - edge[1] * (p[0] - a[0])
            out[i] = orientation * cross / length if length > 0.0 else -math.inf
        return out

    def stability_margin(self, position_in_world: np.ndarray) -> float:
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
        p = np.asarray(position_in_world, dtype=float)
        if self.stability_margin(p) >= 0.0:
            return p.copy()
        v = self.vertices_in_world
        best, best_distance = v[0].copy(), math.inf
        for i in range(3):
            a, b = v[i], v[(i + 1) % 3]
            edge = b - a
            t = float(np.clip((p - a) @ edge / max(edge @ edge, 1e-300), 0.0, 1.0))
            q = a + t * edge
            distance = float(np.hypot(*(q - p)))
            if distance < best_distance:
                best, best_distance = q, distance
        return best
