"""``ManwayAccumulator``: the paper's average of N = 100 detections, with rejection.

Feed it every detection (found or not) while the robot looks, e.g. during the search
sweep (body yaw within +-0.3 rad over 2 s, repeated); it answers None while collecting,
then one ``ManwayEstimate`` averaged over ``n_samples`` detections, or a
``ManwayNotFound`` after ``max_attempts`` images without enough of them. Averaging is
done in the world frame, so the camera may move between detections.

The average: each detection's corners are put in the order of the first one's (cyclic
shift, as the long side's direction is ambiguous); detections whose corners lie more
than ``outlier_distance`` from the element-wise median are dropped; the rest are
averaged and the result checked for plausibility again.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

import numpy as np

from models.column import ColumnGeometry, Manway
from player.perception.manway_estimate import ManwayEstimate, ManwayNotFound, ManwayResult
from player.perception.plausibility import PlausibilityConfig, check_plausibility


@dataclass(frozen=True, slots=True)
class ManwayAccumulatorConfig:
    """Parameters of the averaging."""

    n_samples: int = 100  # [-] detections averaged, the paper's 100
    max_attempts: int = 400  # [-] images after which the accumulator gives up
    outlier_distance: float = 0.03  # [m] corner distance to the median beyond which a
    # detection is dropped
    plausibility: PlausibilityConfig = field(default_factory=PlausibilityConfig)


class ManwayAccumulator:
    """Collects single detections of one tray's manway and averages them.

    Args:
        manway: the manway the column says is there.
        tray_radius: [m] plate radius r_p.
        config: averaging parameters.
    """

    def __init__(
        self,
        manway: Manway,
        tray_radius: float,
        config: ManwayAccumulatorConfig = ManwayAccumulatorConfig(),
    ) -> None:
        self.manway = manway
        self.tray_radius = tray_radius
        self.config = config
        self._vertices = np.empty((config.n_samples, 4, 3))
        self._residuals = np.empty(config.n_samples)
        self._confidences = np.empty(config.n_samples)
        self.reset()

    @classmethod
    def from_column(
        cls,
        column: ColumnGeometry,
        tray: int,
        config: ManwayAccumulatorConfig = ManwayAccumulatorConfig(),
    ) -> ManwayAccumulator:
        """The accumulator for tray ``tray``'s manway in ``column``."""
        return cls(column.trays[tray].manway, column.tray_radius, config)

    def reset(self) -> None:
        """Forget every detection (e.g. before a new search)."""
        self.n_detections = 0
        self.n_attempts = 0
        self.failures: collections.Counter[str] = collections.Counter()
        self._timestamp = 0.0

    def add(self, result: ManwayResult) -> ManwayResult | None:
        """Take one detection; return the averaged result once there is one, else None.

        After a result is returned the accumulator keeps its samples until :meth:`reset`.
        """
        self.n_attempts += 1
        self._timestamp = result.timestamp
        if isinstance(result, ManwayNotFound):
            self.failures[result.reason.split(":")[0]] += 1
        elif self.n_detections < self.config.n_samples:
            vertices = result.vertices_in_world
            if self.n_detections > 0:
                reference = self._vertices[0]
                shift = int(
                    np.argmin(
                        [np.linalg.norm(np.roll(vertices, k, axis=0) - reference) for k in range(4)]
                    )
                )
                vertices = np.roll(vertices, shift, axis=0)
            self._vertices[self.n_detections] = vertices
            self._residuals[self.n_detections] = result.residual
            self._confidences[self.n_detections] = result.confidence
            self.n_detections += 1
        if self.n_detections >= self.config.n_samples:
            return self.estimate()
        if self.n_attempts >= self.config.max_attempts:
            return ManwayNotFound(self._shortfall(), self._timestamp, self.n_detections)
        return None

    def estimate(self) -> ManwayResult:
        """The average of the detections so far (whether or not ``n_samples`` are in)."""
        n = self.n_detections
        if n == 0:
            return ManwayNotFound(self._shortfall(), self._timestamp, 0)
        vertices = self._vertices[:n]
        median = np.median(vertices, axis=0)
        distance = np.linalg.norm(vertices - median, axis=2).max(axis=1)
        inlier = distance <= self.config.outlier_distance
        n_inliers = int(inlier.sum())
        if 2 * n_inliers <= n:
            return ManwayNotFound(
                f"detections disagree: only {n_inliers} of {n} lie within "
                f"{self.config.outlier_distance} m of their median",
                self._timestamp,
                n,
            )
        mean = vertices[inlier].mean(axis=0)
        spread = float(np.sqrt(np.mean(np.sum(np.square(vertices[inlier] - mean), axis=2))))
        estimate = ManwayEstimate.from_vertices(
            mean,
            self.manway.center_in_tray,
            n_samples=n_inliers,
            residual=float(np.sqrt(np.mean(np.square(self._residuals[:n][inlier])))),
            spread=spread,
            timestamp=self._timestamp,
            confidence=float(np.mean(self._confidences[:n][inlier]) * n_inliers / n),
        )
        reason = check_plausibility(
            estimate, self.manway, self.tray_radius, self.config.plausibility
        )
        if reason is not None:
            return ManwayNotFound(f"averaged estimate rejected: {reason}", self._timestamp, n)
        return estimate

    def _shortfall(self) -> str:
        common = (
            ", ".join(f"{reason} ({count})" for reason, count in self.failures.most_common(3))
            or "none"
        )
        return (
            f"too few detections: {self.n_detections} of {self.config.n_samples} in "
            f"{self.n_attempts} images; failures: {common}"
        )
