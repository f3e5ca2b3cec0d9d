"""What perception tells the player: a ``ManwayEstimate`` or a ``ManwayNotFound``.

Vertex order and sign conventions follow :meth:`models.column.Manway.vertices_in_tray`:
with u along the long side and w along the short side (u, w, up right-handed), the
corners are (+u, +w), (-u, +w), (-u, -w), (+u, -w), counter-clockwise seen from above.
A rectangle's long side has no preferred direction, so ``yaw`` is reported in
(-pi/2, pi/2]; compare with a column's manway modulo pi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True)
class ManwayEstimate:
    """The manway as measured, in the world frame.

    Attributes:
        vertices_in_world: (4, 3) [m] corners on the plate's top surface, in the order above.
        center_in_world: (3,) [m] centre of the hole on the top surface.
        tray_center_in_world: (3,) [m] the tray's centre: the hole's centre minus the
            known offset ``Manway.center_in_tray``, as the paper derives it.
        yaw: [rad] world x axis to the long side, in (-pi/2, pi/2].
        length: [m] long side, the paper's L_l.
        width: [m] short side, the paper's L_s.
        n_samples: detections averaged (1 for a single detection).
        residual: [m] RMS distance of the observed hole edges to the fitted rectangle,
            over all samples.
        spread: [m] RMS distance of the samples' vertices to the averaged ones (0 for one).
        timestamp: [s] time of the last detection used.
        confidence: [-] in [0, 1]; lower with fewer valid pixels, less of each side seen,
            larger residuals or more rejected detections.
    """

    vertices_in_world: np.ndarray
    center_in_world: np.ndarray
    tray_center_in_world: np.ndarray
    yaw: float
    length: float
    width: float
    n_samples: int
    residual: float
    spread: float
    timestamp: float
    confidence: float

    found = True

    @classmethod
    def from_vertices(
        cls, vertices_in_world: np.ndarray, center_in_tray: tuple[float, float], **fields: Any
    ) -> ManwayEstimate:
        """Build from four corners (4, 3) [m] in any cyclic order, counter-clockwise.

        The corners are re-ordered so that ``yaw`` is canonical; centre, size and the
        tray centre follow from them. ``fields`` gives the remaining attributes.
        """
        vertices = np.asarray(vertices_in_world, dtype=float)
        long_side = 0.5 * ((vertices[0] - vertices[1]) + (vertices[3] - vertices[2]))[:2]
        short_side = 0.5 * ((vertices[0] - vertices[3]) + (vertices[1] - vertices[2]))[:2]
        if np.linalg.norm(short_side) > np.linalg.norm(long_side):
            vertices = np.roll(vertices, -1, axis=0)
            long_side, short_side = short_side, -long_side
        yaw = math.atan2(long_side[1], long_side[0])
        if not -0.5 * math.pi < yaw <= 0.5 * math.pi:
            vertices = np.roll(vertices, 2, axis=0)
            yaw = math.remainder(yaw + math.pi, 2 * math.pi)
        center = vertices.mean(axis=0)
        tray_center = center - np.array([center_in_tray[0], center_in_tray[1], 0.0])
        return cls(
            vertices_in_world=vertices,
            center_in_world=center,
            tray_center_in_world=tray_center,
            yaw=yaw,
            length=float(np.linalg.norm(long_side)),
            width=float(np.linalg.norm(short_side)),
            **fields,
        )


@dataclass(frozen=True, slots=True)
class ManwayNotFound:
    """No trustworthy manway in the measurement(s).

    Attributes:
        reason: what was missing or implausible, for logs and the mission's retry logic.
        timestamp: [s] time of the (last) measurement.
        n_samples: detections that were available (0 for a single failed detection).
    """

    reason: str
    timestamp: float = 0.0
    n_samples: int = 0

    found = False


ManwayResult = ManwayEstimate | ManwayNotFound
