"""``ManwayDetector``: one depth image -> the manway's four corners in the world, or why not.

The steps, all in the camera's optical frame until the last:

1. Back-project the valid pixels (missing: 0 or NaN) to points.
2. Fit the plate: RANSAC plane with its normal near world up and at the height below
   the camera that the camera's pose and the tray's height imply (within
   ``max_height_error``): the tray below, seen through the hole, and horizontal slices
   of the column wall cannot pass for it.
3. Label pixels: *plate* (within ``plate_band`` of the plane) and *hole* (more than
   ``hole_depth`` below it: seen through the hole, on the next tray or the wall); the
   hole is the largest connected hole region.
4. Intersect every pixel's ray with the plate plane (exact, whatever the depth noise) and
   write the crossings in 2-D plane axes. Where a plate pixel and a hole pixel follow
   each other along an image row or column (missing pixels between them allowed), the
   midpoint of their crossings samples the hole's edge.
5. Fit a rectangle to the edge samples (:func:`fit_rectangle`), starting from the
   minimum-area rectangle of the hole's crossings. An edge whose inner face the camera
   sees (the far side and the sides) shows its *bottom* corner, so those samples are
   crossings with the plate's bottom plane, ``plate_thickness`` lower; then refit.
6. Require each side to be seen over ``min_side_coverage`` of its length (else the hole
   is partly out of view), map the corners to the world, :math:`v^G = R v^P + p`, and
   check plausibility (:func:`check_plausibility`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from models.column import ColumnGeometry, Manway
from player.perception.camera_intrinsics import CameraIntrinsics
from player.perception.manway_estimate import ManwayEstimate, ManwayNotFound, ManwayResult
from player.perception.plane_fit import Plane, PlaneFitConfig, fit_plane_ransac
from player.perception.plausibility import PlausibilityConfig, check_plausibility
from player.perception.rectangle_fit import (
    Rectangle,
    fit_rectangle,
    minimum_area_rectangle,
    side_coverage,
)
from player.perception.sensor_checks import checked_camera_pose, checked_depth_image

_PLATE, _HOLE, _OTHER, _MISSING = 1, 2, 0, -1


@dataclass(frozen=True, slots=True)
class ManwayDetectorConfig:
    """Parameters of the single-image manway detector."""

    plane: PlaneFitConfig = field(default_factory=PlaneFitConfig)
    plausibility: PlausibilityConfig = field(default_factory=PlausibilityConfig)
    min_valid_pixels: int = 2000  # [-] fewer valid pixels: nothing to see
    min_plate_points: int = 1500  # [-] fewer plate inliers: no plate in view
    plate_band: float = 0.02  # [m] distance to the plane of a plate pixel
    hole_depth: float = 0.10  # [m] depth below the plate of a pixel seen through the hole
    max_height_error: float = 0.12  # [m] error of the camera's height above the plate
    min_hole_pixels: int = 300  # [-] fewer hole pixels: no hole in view
    max_gap: int = 8  # [px] missing pixels allowed between a plate and a hole pixel
    max_pair_distance: float = 0.05  # [m] largest gap, in the plane, across an edge
    min_edge_samples: int = 60  # [-] fewer edge samples: no rectangle
    max_edge_samples: int = 1200  # [-] more edge samples are thinned evenly before the fit
    hole_stride: int = 4  # [-] every k-th hole pixel seeds the minimum-area rectangle
    side_tolerance: float = 0.02  # [m] distance of a sample that counts for a side
    min_side_coverage: float = 0.3  # [-] fraction of each side that must be seen
    fit_scale: float = 0.008  # [m] soft-L1 scale of the rectangle fit
    nominal_valid_fraction: float = 0.5  # [-] valid pixels of a good view, for confidence
    seed: int = 0  # seed of the RANSAC hypotheses


class ManwayDetector:
    """Finds one tray's manway in depth images.

    Args:
        intrinsics: the depth camera.
        manway: the manway the column says is on this tray (size and offset).
        tray_radius: [m] plate radius r_p.
        plate_thickness: [m] plate thickness.
        plate_height: [m] world z of the plate's top surface; with the camera's pose it
            bounds the plane fit, so the tray seen through the hole is never taken for it.
        config: detector parameters.

    Attributes:
        last_plane: the plate's plane fitted in the last image, in the optical frame (its
            normal toward the camera, its offset the camera's height above the plate), or
            ``None`` if that image had no plate: what a camera check compares with the
            robot's kinematics.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        manway: Manway,
        tray_radius: float,
        plate_thickness: float,
        plate_height: float,
        config: ManwayDetectorConfig = ManwayDetectorConfig(),
    ) -> None:
        self.intrinsics = intrinsics
        self.manway = manway
        self.tray_radius = tray_radius
        self.plate_thickness = plate_thickness
        self.plate_height = plate_height
        self.config = config
        self.rng = np.random.default_rng(config.seed)
        self._rays = intrinsics.ray_directions()
        self.last_plane: Plane | None = None

    @classmethod
    def from_column(
        cls,
        intrinsics: CameraIntrinsics,
        column: ColumnGeometry,
        tray: int,
        config: ManwayDetectorConfig = ManwayDetectorConfig(),
    ) -> ManwayDetector:
        """The detector of tray ``tray``'s manway in ``column``."""
        return cls(
            intrinsics,
            column.trays[tray].manway,
            column.tray_radius,
            column.plate_thickness,
            column.trays[tray].height,
            config,
        )

    def detect(
        self, depth: np.ndarray, transform_camera_to_world: np.ndarray, timestamp: float = 0.0
    ) -> ManwayResult:
        """The manway in one depth image, as a one-sample ``ManwayEstimate``, or why not.

        Args:
            depth: (height, width) [m] depth along the optical axis; 0 or NaN = missing.
            transform_camera_to_world: (4, 4) pose of the optical frame at the image's time.
            timestamp: [s] the image's time.

        Raises:
            SensorError: the image has the wrong shape, is empty, or holds inf or negative
                depths; or the pose is not a finite rigid transform.
        """
        depth = checked_depth_image(depth, self.intrinsics.shape)
        rotation, position = checked_camera_pose(transform_camera_to_world)
        config = self.config
        self.last_plane = None
        valid = depth > 0.0  # NaN compares False
        n_valid = int(valid.sum())
        if n_valid < config.min_valid_pixels:
            return ManwayNotFound(
                f"only {n_valid} valid depth pixels (at least {config.min_valid_pixels})", timestamp
            )
        points = self._rays[valid] * depth[valid, None]
        up_in_camera = rotation[2]  # world z in the camera frame (row of R = column of R^T)
        height = position[2] - self.plate_height  # expected camera height above the plate
        plane = fit_plane_ransac(
            points,
            self.rng,
            config.plane,
            up_in_camera,
            (height - config.max_height_error, height + config.max_height_error),
        )
        if plane is None or plane.n_inliers < config.min_plate_points:
            found = 0 if plane is None else plane.n_inliers
            return ManwayNotFound(
                f"no plate in view: {found} points on a level plane "
                f"(at least {config.min_plate_points})",
                timestamp,
            )
        self.last_plane = plane

        labels = np.full(depth.shape, _MISSING, dtype=np.int8)
        distance = plane.signed_distance(points)
        labels[valid] = np.where(
            np.abs(distance) < config.plate_band,
            _PLATE,
            np.where(distance < -config.hole_depth, _HOLE, _OTHER),
        )
        hole = self._main_hole(labels == _HOLE)
        labels[(labels == _HOLE) & ~hole] = _OTHER
        n_hole = int(hole.sum())
        if n_hole < config.min_hole_pixels:
            return ManwayNotFound(
                f"no hole in view: {n_hole} pixels below the plate "
                f"(at least {config.min_hole_pixels})",
                timestamp,
            )

        first, second = self._edge_pairs(labels)
        if first.size > config.max_edge_samples:  # evenly thinned, for the fit's speed
            step = -(-first.size // config.max_edge_samples)
            first, second = first[::step], second[::step]
        crossing_first, crossing_second = (
            self._crossings(plane, first),
            self._crossings(plane, second),
        )
        samples_top = 0.5 * (crossing_first + crossing_second)
        gap = np.linalg.norm(crossing_first - crossing_second, axis=1)
        keep = np.isfinite(gap) & (gap < config.max_pair_distance)
        first, second, samples_top = first[keep], second[keep], samples_top[keep]
        if first.size < config.min_edge_samples:
            return ManwayNotFound(
                f"only {first.size} samples of the hole's edges "
                f"(at least {config.min_edge_samples})",
                timestamp,
            )
        thickness = self.plate_thickness
        samples_bottom = 0.5 * (
            self._crossings(plane, first, thickness) + self._crossings(plane, second, thickness)
        )
        inside = self._crossings(plane, np.flatnonzero(hole)[:: config.hole_stride])
        initial = minimum_area_rectangle(inside[np.isfinite(inside).all(axis=1)])
        if initial is None:
            return ManwayNotFound("the hole's crossings span no area", timestamp)
        rough, _ = fit_rectangle(samples_top, initial, config.fit_scale)
        samples = np.where(
            self._face_visible(rough, samples_top)[:, None], samples_bottom, samples_top
        )
        rectangle, residuals = fit_rectangle(samples, rough, config.fit_scale)
        coverage = side_coverage(rectangle, samples, config.side_tolerance)
        worst = int(np.argmin(coverage))
        if coverage[worst] < config.min_side_coverage:
            return ManwayNotFound(
                f"side {worst} of the hole seen over {100 * coverage[worst]:.0f} % of its "
                f"length (at least {100 * config.min_side_coverage:.0f} %): the hole is "
                "partly out of view or occluded",
                timestamp,
            )
        near = np.abs(residuals) < config.side_tolerance
        rms = float(np.sqrt(np.mean(np.square(residuals[near])))) if near.any() else np.inf

        corners = rectangle.vertices()
        origin, axes = self._plane_axes(plane)
        vertices_in_camera = origin + corners[:, :1] * axes[0] + corners[:, 1:] * axes[1]
        vertices_in_world = vertices_in_camera @ rotation.T + position
        confidence = (
            min(1.0, n_valid / depth.size / config.nominal_valid_fraction)
            * min(1.0, float(coverage.min()) / 0.6)
            * max(0.0, 1.0 - rms / config.plausibility.max_residual)
        )
        estimate = ManwayEstimate.from_vertices(
            vertices_in_world,
            self.manway.center_in_tray,
            n_samples=1,
            residual=rms,
            spread=0.0,
            timestamp=timestamp,
            confidence=confidence,
        )
        reason = check_plausibility(estimate, self.manway, self.tray_radius, config.plausibility)
        if reason is not None:
            return ManwayNotFound(reason, timestamp)
        return estimate

    # ------------------------------------------------------------------------ steps
    def _main_hole(self, hole: np.ndarray) -> np.ndarray:
        """The largest connected hole region, bridging dropout gaps of a few pixels."""
        closed = (
            ndimage.binary_closing(hole, structure=np.ones((3, 3)), iterations=2, border_value=0)
            | hole
        )
        regions, n_regions = ndimage.label(closed, structure=np.ones((3, 3)))
        if n_regions == 0:
            return hole
        counts = np.bincount(regions[hole], minlength=n_regions + 1)
        counts[0] = 0
        return hole & (regions == int(np.argmax(counts)))

    @staticmethod
    def _plane_axes(plane: Plane) -> tuple[np.ndarray, np.ndarray]:
        """The plane's origin (3,) [m] (the camera's foot on it) and axes (2, 3).

        The first axis is the camera's x axis (about level) projected on the plane, the
        second the normal cross the first, so that (first, second, normal) is
        right-handed and counter-clockwise in the plane is counter-clockwise from above.
        """
        normal = plane.normal
        right = np.array([1.0, 0.0, 0.0])
        first_axis = right - (right @ normal) * normal
        first_axis /= np.linalg.norm(first_axis)
        return -plane.offset * normal, np.stack([first_axis, np.cross(normal, first_axis)])

    def _crossings(self, plane: Plane, pixels: np.ndarray, depth_below: float = 0.0) -> np.ndarray:
        """Where the rays of flat pixel indices (n,) cross the plane lowered by
        ``depth_below`` [m]: (n, 2) [m] in the plane's axes, NaN for rays that miss it."""
        origin, axes = self._plane_axes(plane)
        rays = self._rays.reshape(-1, 3)[pixels]
        along = rays @ plane.normal
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(along < -1e-6, -(plane.offset + depth_below) / along, np.nan)
        return (scale[:, None] * rays - origin) @ axes.T

    def _edge_pairs(self, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat indices of (earlier, later) pixels along rows and columns that are a plate
        and a hole pixel in either order, with at most ``max_gap`` missing pixels between."""
        height, width = labels.shape
        flat = np.arange(height * width).reshape(height, width)
        firsts, seconds = [], []
        for grid, ids in ((labels, flat), (labels.T, flat.T)):
            position = np.where(grid != _MISSING, np.arange(grid.shape[1]), -1)
            last = np.maximum.accumulate(position, axis=1)
            previous = np.full_like(last, -1)
            previous[:, 1:] = last[:, :-1]
            rows, columns = np.nonzero((grid == _PLATE) | (grid == _HOLE))
            before = previous[rows, columns]
            ok = (before >= 0) & (columns - before <= self.config.max_gap + 1)
            rows, columns, before = rows[ok], columns[ok], before[ok]
            pair = (grid[rows, before] + grid[rows, columns]) == _PLATE + _HOLE
            firsts.append(ids[rows[pair], before[pair]])
            seconds.append(ids[rows[pair], columns[pair]])
        return np.concatenate(firsts), np.concatenate(seconds)

    @staticmethod
    def _face_visible(rectangle: Rectangle, samples: np.ndarray) -> np.ndarray:
        """For each edge sample, whether the camera sees the inner face of its side.

        The camera stands over the plane's origin; it sees a side's inner face when it
        is on the hole's side of that side's line.
        """
        camera = rectangle.local(np.zeros((1, 2)))[0]
        half_l, half_w = 0.5 * rectangle.length, 0.5 * rectangle.width
        visible = np.array(
            [camera[1] < half_w, camera[0] > -half_l, camera[1] > -half_w, camera[0] < half_l]
        )
        distance, _ = rectangle.side_distances(samples)
        return visible[np.argmin(distance, axis=1)]
