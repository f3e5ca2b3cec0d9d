"""Collision screening: which (ball, solid) clearances the NLP needs to carry.

The fine cover has 87 balls and five solids, checked at every knot and at
``collision_checks`` points inside every interval: some 27 000 inequalities, most of them
between a ball and a solid a metre apart, which only slow the NLP's construction and
every IPOPT iteration. Screening keeps the (ball, solid) pairs whose gap

.. math::

    g = d - (r + m) \\quad (d: \\text{ball centre to solid})

falls below ``distance`` somewhere along a reference motion (the warm start), and the
NLP is solved with those only, at every check. Afterwards every clearance is evaluated at the solution: if one is violated,
the motion is screened again around the solution and re-solved (:mod:`trajopt.pipeline`).
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from trajopt.collision_spheres import COVERS
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import PLATE_SOLIDS

Check = tuple[int, int]  # (interval or knot j, k): k = 0 the knot j, k >= 1 inside (j, j+1)
LOWER = PLATE_SOLIDS.index("lower")


def check_points(n_knots: int, checks: int, static: bool) -> list[Check]:
    """Every place the NLP checks collisions: the knots and, unless ``static``, ``checks``
    points inside each interval."""
    points: list[Check] = []
    for j in range(n_knots):
        points.append((j, 0))
        if not static and j + 1 < n_knots:
            points += [(j, k) for k in range(1, checks + 1)]
    return points


def interpolate(q0: cs.MX | np.ndarray, q1: cs.MX | np.ndarray, fraction: float) -> cs.MX:
    """Configuration ``fraction`` of the way between two knots as the library sampler
    interpolates it (positions and joints linear, the quaternion normalised linear)."""
    mean = (1 - fraction) * q0 + fraction * q1
    quat = mean[3:7] / cs.sqrt(cs.sumsqr(mean[3:7]))
    return cs.vertcat(mean[0:3], quat, mean[7:])


def configuration_at(q: np.ndarray, check: Check, checks: int) -> np.ndarray:
    """(nq,) the configuration of motion ``q`` (K+1, nq) at ``check``."""
    j, k = check
    if k == 0:
        return q[j]
    return np.asarray(interpolate(q[j], q[j + 1], k / (checks + 1))).ravel()


def gaps(
    knots: KnotFunctions,
    cover: str,
    q: np.ndarray,
    geometry: np.ndarray,
    margin: float,
    wall: float,
) -> np.ndarray:
    """(n_balls, n_solids) [m] gaps ``d - (r + m)`` of every ball at configuration ``q``."""
    values = np.asarray(knots.collisions[cover](q, geometry, margin, wall))
    clear = np.array([s.radius + margin for s in COVERS[cover]])[:, None]
    out = np.sqrt(np.maximum(values + clear**2, 0.0)) - clear
    out[:, LOWER] = values[:, LOWER]
    return out


def screen(
    knots: KnotFunctions,
    cover: str,
    q: np.ndarray,
    geometry: np.ndarray,
    margin: float,
    wall: float,
    checks: int,
    distance: float,
) -> dict[Check, set[int]]:
    """Per check point of motion ``q`` (K+1, nq), the column-major entries of the
    clearance matrix whose gap is below ``distance`` [m] somewhere along the motion: a
    (ball, solid) pair that comes near once is checked everywhere (screened per check,
    the solution moved balls by 36 cm into solids they had been far from)."""
    points = check_points(len(q), checks, static=False)
    nearest = np.full(len(COVERS[cover]) * len(PLATE_SOLIDS), np.inf)
    for check in points:
        g = gaps(knots, cover, configuration_at(q, check, checks), geometry, margin, wall)
        np.minimum(nearest, g.ravel(order="F"), out=nearest)
    near = {int(e) for e in np.nonzero(nearest < distance)[0]}
    return {check: near for check in points}


def worst_violation(
    knots: KnotFunctions,
    cover: str,
    q: np.ndarray,
    geometry: np.ndarray,
    margin: float,
    wall: float,
    checks: int,
    required: dict[Check, list[int]],
) -> float:
    """[m] the deepest violation ``max(-gap)`` over the ``required`` entries of motion
    ``q`` (0 when every one holds)."""
    worst = 0.0
    for check, entries in required.items():
        g = gaps(knots, cover, configuration_at(q, check, checks), geometry, margin, wall)
        flat = g.ravel(order="F")[entries]
        if flat.size:
            worst = max(worst, float(-flat.min()))
    return worst
