"""A rectangle in a plane: its minimum-area enclosure and a robust fit to edge samples.

The rectangle with centre c, yaw theta and sides L >= W has, in its own axes
:math:`q = R(\\theta)^\\top (p - c)`, the signed distance

.. math::

    \\operatorname{sd}(p) = \\|\\max(|q| - h, 0)\\| + \\min(\\max_i(|q_i| - h_i), 0),
    \\qquad h = (L/2, W/2),

and :func:`fit_rectangle` solves :math:`\\min \\sum_k \\rho(\\operatorname{sd}(p_k)^2)` over
(c, theta, L, W) with the soft-L1 loss rho (``scipy.optimize.least_squares``), so that
samples of the edges pull each side onto them and stray samples weigh little.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import ConvexHull, QhullError

_HALF = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


@dataclass(frozen=True, slots=True)
class Rectangle:
    """A rectangle in a plane, canonical: ``length >= width``, ``yaw`` in (-pi/2, pi/2].

    Attributes:
        center: (2,) [m] centre.
        yaw: [rad] angle from the first axis to the long side.
        length: [m] long side.
        width: [m] short side.
    """

    center: np.ndarray
    yaw: float
    length: float
    width: float

    @classmethod
    def canonical(cls, center: np.ndarray, yaw: float, length: float, width: float) -> Rectangle:
        """The same rectangle with sides swapped and yaw wrapped into canonical form."""
        length, width = abs(length), abs(width)
        if width > length:
            length, width, yaw = width, length, yaw + 0.5 * math.pi
        yaw = math.remainder(yaw, math.pi)
        if yaw <= -0.5 * math.pi:
            yaw += math.pi
        return cls(np.asarray(center, dtype=float), yaw, length, width)

    @property
    def rotation(self) -> np.ndarray:
        """Rotation (2, 2) from the rectangle's axes to the plane's."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def vertices(self) -> np.ndarray:
        """Corners (4, 2) [m], counter-clockwise, in :meth:`models.column.Manway` order."""
        return (_HALF * [0.5 * self.length, 0.5 * self.width]) @ self.rotation.T + self.center

    def local(self, points: np.ndarray) -> np.ndarray:
        """Points (n, 2) [m] in the rectangle's axes (long side first)."""
        return (points - self.center) @ self.rotation

    def side_distances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances (n, 4) [m] of points (n, 2) to the lines of the four sides, and the
        points' positions (n, 4) [-] along each side, 0 at its first vertex and 1 at its
        last; side k runs from vertex k to vertex k + 1 of :meth:`vertices`."""
        local = self.local(points)
        half_l, half_w = 0.5 * self.length, 0.5 * self.width
        u, w = local[:, 0], local[:, 1]
        distance = np.abs(np.stack([w - half_w, u + half_l, w + half_w, u - half_l], axis=1))
        along = np.stack(
            [
                (half_l - u) / self.length,
                (half_w - w) / self.width,
                (u + half_l) / self.length,
                (w + half_w) / self.width,
            ],
            axis=1,
        )
        return distance, along

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (n,) [m] to the boundary, negative inside."""
        return _box_signed_distance(self.local(points), 0.5 * self.length, 0.5 * self.width)


def _box_signed_distance(local: np.ndarray, half_l: float, half_w: float) -> np.ndarray:
    q = np.abs(local) - [half_l, half_w]
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


def minimum_area_rectangle(points: np.ndarray) -> Rectangle | None:
    """The smallest rectangle enclosing points (n, 2), or None if they span no area.

    The convex hull comes from Qhull (``scipy.spatial.ConvexHull``); the optimum has a
    side along one of the hull's edges (Freeman and Shapira 1975), so every edge
    direction is tried (rotating calipers, vectorised).
    """
    try:
        hull = points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return None
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.arctan2(edges[:, 1], edges[:, 0])
    c, s = np.cos(angles), np.sin(angles)
    along = hull @ np.stack([c, s])  # (hull points, edges)
    across = hull @ np.stack([-s, c])
    spans_along = along.max(axis=0) - along.min(axis=0)
    spans_across = across.max(axis=0) - across.min(axis=0)
    best = int(np.argmin(spans_along * spans_across))
    mid_along = 0.5 * (along[:, best].max() + along[:, best].min())
    mid_across = 0.5 * (across[:, best].max() + across[:, best].min())
    center = mid_along * np.array([c[best], s[best]]) + mid_across * np.array([-s[best], c[best]])
    return Rectangle.canonical(
        center, float(angles[best]), float(spans_along[best]), float(spans_across[best])
    )


def rectangle_residuals(x: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """Signed distances (n,) [m] of samples (n, 2) to the rectangle x = (c, theta, L, W)."""
    c, s = math.cos(x[2]), math.sin(x[2])
    local = (samples - x[:2]) @ np.array([[c, -s], [s, c]])
    return _box_signed_distance(local, 0.5 * x[3], 0.5 * x[4])


def rectangle_jacobian(x: np.ndarray, samples: np.ndarray) -> np.ndarray:
    r"""Jacobian (n, 5) of :func:`rectangle_residuals` with respect to x.

    With :math:`q = R^\top (p - c)`, :math:`a = |q| - h`: outside (some :math:`a_i > 0`)
    :math:`\partial \operatorname{sd} / \partial q = \operatorname{sign}(q)
    \max(a, 0) / \operatorname{sd}`, inside only the largest :math:`a_i` counts; then
    :math:`\partial q / \partial c = -R^\top`,
    :math:`\partial q / \partial \theta = (q_2, -q_1)` and
    :math:`\partial a / \partial (L, W) = -\tfrac12 I`.
    """
    c, s = math.cos(x[2]), math.sin(x[2])
    rotation = np.array([[c, -s], [s, c]])
    local = (samples - x[:2]) @ rotation
    excess = np.abs(local) - [0.5 * x[3], 0.5 * x[4]]
    positive = np.maximum(excess, 0.0)
    outside_norm = np.linalg.norm(positive, axis=1)
    outside = outside_norm > 0.0
    gradient_a = np.zeros_like(local)
    gradient_a[outside] = positive[outside] / outside_norm[outside, None]
    inside = np.flatnonzero(~outside)
    gradient_a[inside, np.argmax(excess[inside], axis=1)] = 1.0
    gradient_q = gradient_a * np.sign(local)
    jacobian = np.empty((samples.shape[0], 5))
    jacobian[:, :2] = -gradient_q @ rotation.T
    jacobian[:, 2] = gradient_q[:, 0] * local[:, 1] - gradient_q[:, 1] * local[:, 0]
    jacobian[:, 3:] = -0.5 * gradient_a
    return jacobian


def fit_rectangle(
    samples: np.ndarray, initial: Rectangle, scale: float = 0.01
) -> tuple[Rectangle, np.ndarray]:
    """Fit a rectangle to samples (n, 2) [m] of its edges, starting from ``initial``.

    Args:
        samples: points observed on the rectangle's boundary.
        initial: the starting guess (e.g. :func:`minimum_area_rectangle` of the inside).
        scale: [m] residual beyond which the soft-L1 loss grows linearly.

    Returns:
        The fitted rectangle (canonical form) and the samples' signed distances (n,) [m].
    """
    x0 = np.array([*initial.center, initial.yaw, initial.length, initial.width])
    solution = least_squares(
        rectangle_residuals,
        x0,
        jac=rectangle_jacobian,
        args=(samples,),
        loss="soft_l1",
        f_scale=scale,
        x_scale="jac",
        max_nfev=60,
    )
    x = solution.x
    fitted = Rectangle.canonical(x[:2], float(x[2]), float(x[3]), float(x[4]))
    return fitted, fitted.signed_distance(samples)


def side_coverage(
    rectangle: Rectangle, samples: np.ndarray, tolerance: float, n_bins: int = 16
) -> np.ndarray:
    """Fraction (4,) [-] of each side's length that samples within ``tolerance`` [m] touch.

    Side k runs from vertex k to vertex k + 1 (:meth:`Rectangle.vertices`); each side is
    cut into ``n_bins`` pieces and the fraction holding at least one sample is returned.
    """
    distance, along = rectangle.side_distances(samples)
    nearest = np.argmin(distance, axis=1)
    coverage = np.zeros(4)
    for side in range(4):
        chosen = (nearest == side) & (distance[:, side] < tolerance)
        position = along[chosen, side]
        position = position[(position >= 0.0) & (position <= 1.0)]
        bins = np.unique(np.minimum((position * n_bins).astype(int), n_bins - 1))
        coverage[side] = bins.size / n_bins
    return coverage
