"""``ManwayScene``: the two plates around a manway as the optimiser sees them.

Transition frame (the NLP's frame): origin at the hole's centre on the upper plate's top
surface, z up, **x along the robot's heading**, across the hole's short side, y along the
long side. It is the manway frame of :mod:`models.column` (x along the long side) turned
by -90 deg about z: ``p_manway = R_z(-90 deg) p_transition``, i.e. the robot heads along
the manway frame's -y axis. In the default column (manway yaw 90 deg) that is world +x,
the heading of ``robot_start``.

Solids (all in the transition frame):

* upper plate: the slab ``z in [-t, 0]`` outside the hole ``|x| < w/2, |y| < L/2``, written
  as four boxes (near edge ``x < -w/2``, far edge ``x > w/2``, two sides) extending
  ``EXTENT`` beyond the hole. The near and side boxes are extended down to the lower
  plate (``z in [-s, 0]``): the robot never goes back under the plate it leaves, nor
  under the hole's long sides, which is conservative and stops the optimiser from
  tunnelling a sphere through the 6 mm plate between two checks. The far part is a wall
  from the plate's underside to ``CollocationConfig.far_wall_height`` above it: the
  robot never goes over it (the arm reaches through the hole, and the robot ends
  standing under it), and a ball that came down over it could cut through a 6 mm slab
  between two checks; from below it is the real slab;
* lower plate: the half-space ``z < -s``. Assumption: the lower tray's own manway (on the
  other side of the column) is farther than ``lower_plate_solid_from`` behind the hole's
  centre, so the lower plate is solid for ``x >= lower_plate_solid_from``;
  :meth:`ManwayScene.check_column` verifies it for a given column.

A sphere of radius r centred at p clears a box of centre c and half sizes e when

.. math::

    d^2(p) = \\sum_i \\max(|p_i - c_i| - e_i, 0)^2 \\ge (r + m)^2,

which is C1 and needs no square root; the lower plate asks :math:`p_z + s \\ge r + m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as cs
import numpy as np

from models import INCH, ColumnGeometry
from trajopt.exceptions import TrajoptError

EXTENT = 1.0  # [m] how far the modelled upper plate reaches beyond the hole
# [m] the tray spacings whose library (transitions and intermediate motions) the toolkit
# builds and verifies (README); real columns are commonly 18-30 in apart. Not 20 in: the
# walker's stance with the arm folded forward stands 0.516 m tall, and its wheel would
# touch a tray 20 in above (the transitions alone built and verified at 20 in).
SUPPORTED_TRAY_SPACING = (22.0 * INCH, 26.0 * INCH)
# The solids a collision ball keeps clear of, in the column order of
# ``KnotFunctions.collision``: the upper plate's four boxes, then the lower plate.
PLATE_SOLIDS = ("near", "far", "left", "right", "lower")
SOLID_OF_SURFACE = {"upper": "near", "lower": "lower"}  # the solid a contact stands on
YAW_TRANSITION_TO_MANWAY = -math.pi / 2  # [rad] rotation about z from transition to manway


@dataclass(frozen=True, slots=True)
class ManwayScene:
    """Plate geometry of one transition.

    Attributes:
        spacing: [m] s, drop from the upper plate's top to the lower plate's top.
        thickness: [m] t, plate thickness.
        hole_length: [m] L, the hole's long side (along the transition frame's y).
        hole_width: [m] w, the hole's short side (along the heading x).
        lower_plate_solid_from: [m] x beyond which the lower plate is assumed solid.
        lower_plate_solid_to: [m] x up to which it is (the landing region is
            ``solid_from <= x <= solid_to``, ``|y| <= L/2``; the wheel and the feet land
            there: beyond it the tray may end, in the default column 0.64 m ahead).
    """

    spacing: float = 22.0 * 0.0254
    thickness: float = 0.25 * 0.0254
    hole_length: float = 27.5 * 0.0254
    hole_width: float = 15.0 * 0.0254
    lower_plate_solid_from: float = -0.30
    lower_plate_solid_to: float = 0.45

    @classmethod
    def from_column(cls, column: ColumnGeometry) -> ManwayScene:
        """The scene of ``column``'s transitions (its ``transition_geometry``)."""
        g = column.transition_geometry()
        return cls(g["tray_spacing"], g["plate_thickness"], g["manway_length"], g["manway_width"])

    def as_vector(self) -> np.ndarray:
        """``[s, t, L, w]`` [m], the NLP's geometry parameter."""
        return np.array([self.spacing, self.thickness, self.hole_length, self.hole_width])

    def check_column(self, column: ColumnGeometry, tray: int = 0) -> None:
        """Raise if the tray spacing is outside :data:`SUPPORTED_TRAY_SPACING` or the
        landing region is not solid plate of the tray below ``tray``: it must lie inside
        that tray's disc and clear of its manway."""
        if tray + 1 >= column.n_trays:
            raise TrajoptError(f"{column.source}: tray {tray} has no tray below it")
        low, high = SUPPORTED_TRAY_SPACING
        if not low - 1e-9 <= column.tray_spacing <= high + 1e-9:
            raise TrajoptError(
                f"{column.source}: tray spacing {column.tray_spacing / INCH:.1f} in "
                f"({column.tray_spacing:.3f} m) is outside the supported range "
                f"{low / INCH:.0f}-{high / INCH:.0f} in ({low:.3f}-{high:.3f} m)"
            )
        to_world = column.transform_manway_to_world(tray)
        yaw = math.atan2(to_world[1, 0], to_world[0, 0]) + YAW_TRANSITION_TO_MANWAY
        c, s = math.cos(yaw), math.sin(yaw)
        rotation = np.array([[c, -s], [s, c]])  # transition-frame xy -> world xy
        origin = to_world[:2, 3]
        for x in (self.lower_plate_solid_from, self.lower_plate_solid_to):
            for y in (-self.hole_length / 2, self.hole_length / 2):
                world = origin + rotation @ np.array([x, y])
                if np.hypot(*world) > column.tray_radius:
                    raise TrajoptError(
                        f"{column.source}: the landing region's corner (x, y) = ({x:.3f}, "
                        f"{y:.3f}) m of the transition frame of tray {tray} lies outside "
                        f"tray {tray + 1} (radius {column.tray_radius:.3f} m)"
                    )
        for corner in column.manway_vertices_in_world(tray + 1):
            x = (rotation.T @ (corner - origin))[0]
            if x > self.lower_plate_solid_from:
                raise TrajoptError(
                    f"{column.source}: the manway of tray {tray + 1} reaches x = {x:.3f} m in "
                    f"the transition frame of tray {tray}, inside the landing region assumed "
                    f"solid (x >= {self.lower_plate_solid_from} m)"
                )


def upper_plate_boxes(
    geometry: cs.SX | cs.MX, far_above: cs.SX | cs.MX | float = 0.0
) -> list[tuple[cs.SX, cs.SX]]:
    """(centre (3,), half sizes (3,)) [m] of the upper plate's four boxes.

    Args:
        geometry: ``[s, t, L, w]`` [m] (see :meth:`ManwayScene.as_vector`).
        far_above: [m] the far box reaches this far above the plate's top.
    """
    t, L, w = geometry[1], geometry[2], geometry[3]
    zc, zh = (far_above - t) / 2, (far_above + t) / 2
    s = geometry[0]
    near = (cs.vertcat(-w / 2 - EXTENT / 2, 0, -s / 2), cs.vertcat(EXTENT / 2, EXTENT, s / 2))
    far = (cs.vertcat(w / 2 + EXTENT / 2, 0, zc), cs.vertcat(EXTENT / 2, EXTENT, zh))
    left = (cs.vertcat(0, L / 2 + EXTENT / 2, -s / 2), cs.vertcat(w / 2, EXTENT / 2, s / 2))
    right = (cs.vertcat(0, -L / 2 - EXTENT / 2, -s / 2), cs.vertcat(w / 2, EXTENT / 2, s / 2))
    return [near, far, left, right]


def squared_distance_to_box(point: cs.SX, center: cs.SX, half: cs.SX) -> cs.SX:
    """d^2 [m^2] from ``point`` to an axis-aligned box (0 inside)."""
    excess = cs.fmax(cs.fabs(point - center) - half, 0)
    return cs.dot(excess, excess)
