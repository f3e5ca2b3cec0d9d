"""Robust plane fit (RANSAC) of a point cloud, with an optional prior on the normal.

A plane is :math:`\\{p : n^\\top p + d = 0\\}` with :math:`\\|n\\| = 1`; the signed
distance of a point is :math:`s(p) = n^\\top p + d`. RANSAC draws ``n_hypotheses``
planes through three random points of a subsample, keeps those whose normal lies within
``max_tilt`` of the prior direction, scores each by its inlier count
(:math:`|s| <` ``inlier_threshold``), and refines the best by total least squares
(the SVD of its centred inliers), twice. Optional bounds on the offset d keep, e.g.,
the tray seen through a hole from being taken for the plate the camera stands over.

A hand-written, vectorised RANSAC rather than ``sklearn.linear_model.RANSACRegressor``:
that one fits a regression ``z = f(x, y)`` (singular for planes along the chosen axis),
cannot take the normal prior, costs a Python-level loop per hypothesis, and would pull
in scikit-learn for some 40 lines of numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class PlaneFitConfig:
    """Parameters of the RANSAC plane fit."""

    n_hypotheses: int = 128  # [-] three-point planes drawn
    inlier_threshold: float = 0.012  # [m] distance under which a point supports a plane
    max_fit_points: int = 2500  # [-] subsample size used to score the hypotheses
    max_tilt: float = 0.25  # [rad] largest angle between the normal and the prior


@dataclass(frozen=True, slots=True)
class Plane:
    """A fitted plane ``n . p + d = 0``.

    Attributes:
        normal: unit normal (3,), oriented along the prior direction when one is given.
        offset: [m] the ``d`` above.
        n_inliers: points within the inlier threshold.
        rms: [m] root-mean-square distance of the inliers to the plane.
    """

    normal: np.ndarray
    offset: float
    n_inliers: int
    rms: float

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distances (...,) [m] of points (..., 3), positive along the normal."""
        return points @ self.normal + self.offset


def fit_plane_ransac(
    points: np.ndarray,
    rng: np.random.Generator,
    config: PlaneFitConfig = PlaneFitConfig(),
    normal_prior: np.ndarray | None = None,
    offset_range: tuple[float, float] | None = None,
) -> Plane | None:
    """The plane with the most support among ``points`` (n, 3) [m], or None.

    Args:
        points: the cloud; fewer than three points gives None.
        rng: the random generator of the hypotheses (seed it for repeatable fits).
        config: RANSAC parameters.
        normal_prior: unit direction (3,) the normal should be near (e.g. world up in
            the camera frame); hypotheses tilted more than ``config.max_tilt`` are dropped.
        offset_range: [m] bounds on ``d`` (with the normal along the prior: the height of
            the camera above the plane); hypotheses outside are dropped.

    Returns:
        The refined plane, or None when no admissible hypothesis exists.
    """
    n_points = points.shape[0]
    if n_points < 3:
        return None
    sample = points
    if n_points > config.max_fit_points:
        sample = points[rng.choice(n_points, config.max_fit_points, replace=False)]
    triples = sample[rng.integers(0, sample.shape[0], (config.n_hypotheses, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 1e-9
    normals = normals[keep] / lengths[keep, None]
    anchors = triples[keep, 0]
    if normal_prior is not None:
        alignment = normals @ normal_prior
        normals *= np.where(alignment < 0.0, -1.0, 1.0)[:, None]
        admissible = np.abs(alignment) >= np.cos(config.max_tilt)
        normals, anchors = normals[admissible], anchors[admissible]
    offsets = -np.einsum("ij,ij->i", normals, anchors)
    if offset_range is not None:
        admissible = (offsets >= offset_range[0]) & (offsets <= offset_range[1])
        normals, offsets = normals[admissible], offsets[admissible]
    if normals.shape[0] == 0:
        return None
    support = (np.abs(sample @ normals.T + offsets) < config.inlier_threshold).sum(axis=0)
    best = int(np.argmax(support))
    normal, offset = normals[best], float(offsets[best])
    for _ in range(2):
        inliers = points[np.abs(points @ normal + offset) < config.inlier_threshold]
        if inliers.shape[0] < 3:
            return None
        centroid = inliers.mean(axis=0)
        refined = np.linalg.svd(inliers - centroid, full_matrices=False)[2][2]
        if refined @ normal < 0.0:
            refined = -refined
        normal, offset = refined, float(-refined @ centroid)
    distances = points @ normal + offset
    inlier = np.abs(distances) < config.inlier_threshold
    rms = float(np.sqrt(np.mean(np.square(distances[inlier])))) if inlier.any() else np.inf
    return Plane(normal=normal, offset=offset, n_inliers=int(inlier.sum()), rms=rms)
