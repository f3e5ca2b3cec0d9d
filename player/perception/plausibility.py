"""Whether a manway estimate can be true, given the column it should belong to.

The paper's check: the measured sides must match the known manway size (L_l, L_s), and
the hole must fit on a plate of the known radius r_p around the tray centre derived from
it. Here also: the fit residual must be small and the plate level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.column import Manway
from player.perception.manway_estimate import ManwayEstimate


@dataclass(frozen=True, slots=True)
class PlausibilityConfig:
    """Tolerances of the plausibility check."""

    size_tolerance: float = 0.03  # [m] largest error of the long or the short side
    max_residual: float = 0.012  # [m] largest RMS distance of the edges to the rectangle
    max_plate_tilt: float = 0.15  # [rad] largest angle between the corners' plane and level


def check_plausibility(
    estimate: ManwayEstimate,
    manway: Manway,
    tray_radius: float,
    config: PlausibilityConfig = PlausibilityConfig(),
) -> str | None:
    """The reason ``estimate`` cannot be the manway, or None if it is plausible.

    Args:
        estimate: the measured manway.
        manway: the manway the column description says is there.
        tray_radius: [m] the plate's radius r_p.
        config: tolerances.
    """
    for name, measured, expected in (
        ("long side", estimate.length, manway.length),
        ("short side", estimate.width, manway.width),
    ):
        if abs(measured - expected) > config.size_tolerance:
            return (
                f"implausible size: {name} measured {measured:.3f} m, the column says "
                f"{expected:.3f} m (tolerance {config.size_tolerance:.3f} m)"
            )
    if estimate.residual > config.max_residual:
        return (
            f"the hole's edges are {estimate.residual:.4f} m RMS from a rectangle "
            f"(at most {config.max_residual:.4f} m)"
        )
    vertices = estimate.vertices_in_world
    normal = np.cross(vertices[0] - vertices[2], vertices[1] - vertices[3])
    tilt = math.acos(min(1.0, abs(normal[2]) / max(np.linalg.norm(normal), 1e-12)))
    if tilt > config.max_plate_tilt:
        return f"the corners' plane is tilted {tilt:.3f} rad from level"
    reach = float(
        np.max(np.linalg.norm(vertices[:, :2] - estimate.tray_center_in_world[:2], axis=1))
    )
    if reach >= tray_radius:
        return (
            f"a corner lies {reach:.3f} m from the tray centre derived from the hole, "
            f"off the plate of radius {tray_radius:.3f} m"
        )
    return None
