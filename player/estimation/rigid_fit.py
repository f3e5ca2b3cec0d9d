r"""``rigid_fit_2d``: the rigid motion of the plane that best maps measured points onto
expected ones (the manway's corners as measured onto the column file's).

With the points paired and :math:`m'_k, e'_k` taken about their centroids
:math:`\bar m, \bar e`, the least-squares rotation (Kabsch in 2-D) is

.. math:: \theta = \operatorname{atan2}\Big(\sum_k m'_k \times e'_k,\ \sum_k m'_k \cdot e'_k\Big),

and a point :math:`x` maps to :math:`R(\theta)(x - \bar m) + \bar m + (\bar e - \bar m)`.
"""

from __future__ import annotations

import math

import numpy as np

from player.exceptions import EstimatorError


def rigid_fit_2d(
    measured: np.ndarray, expected: np.ndarray, max_pair_distance: float = 0.15
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Pair each expected point with its nearest measured one and fit the rigid motion.

    Args:
        measured: (N, 2) [m] the points as measured, in the believed world.
        expected: (N, 2) [m] the same points where the map has them.
        max_pair_distance: [m] a pair farther apart than this is not the same point.

    Returns:
        ``(yaw, pivot, shift, order)``: the rotation [rad] about ``pivot`` (2,) [m] (the
        measured centroid), then the translation ``shift`` (2,) [m]; ``order`` (N,) the
        measured point paired with each expected one.

    Raises:
        EstimatorError: the points cannot be paired one to one within the bound.
    """
    measured = np.asarray(measured, dtype=float)[:, :2]
    expected = np.asarray(expected, dtype=float)[:, :2]
    gaps = np.linalg.norm(expected[:, None, :] - measured[None, :, :], axis=2)
    order = gaps.argmin(axis=1)
    worst = float(gaps[np.arange(len(order)), order].max())
    if len(set(order.tolist())) != len(order) or worst > max_pair_distance:
        raise EstimatorError(
            f"the measured manway corners do not pair with the column file's (worst gap "
            f"{worst:.3f} m, bound {max_pair_distance} m): the estimate is lost"
        )
    m = measured[order]
    m_centre, e_centre = m.mean(axis=0), expected.mean(axis=0)
    a, b = m - m_centre, expected - e_centre
    cross = float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]))
    dot = float(np.sum(a * b))
    return math.atan2(cross, dot), m_centre, e_centre - m_centre, order
