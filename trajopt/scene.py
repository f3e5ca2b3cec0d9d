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
  tunnelling a sphere through the 6 mm plate between two checks; only the far part stays
  a thin slab (the robot ends standing under it);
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

from models import ColumnGeometry
from trajopt.exceptions import TrajoptError

EXTENT = 1.0  # [m] how far the modelled upper plate reaches beyond the hole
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
    """

    spacing: float = 22.0 * 0.0254
    thickness: float = 0.25 * 0.0254
    hole_length: float = 27.5 * 0.0254
    hole_width: float = 15.0 * 0.0254
    lower_plate_solid_from: float = -0.30

    @classmethod
    def from_column(cls, column: ColumnGeometry) -> ManwayScene:
        """The scene of ``column``'s transitions (its ``transition_geometry``)."""
        g = column.transition_geometry()
        return cls(g["tray_spacing"], g["plate_thickness"], g["manway_length"], g["manway_width"])

    def as_vector(self) -> np.ndarray:
        """``[s, t, L, w]`` [m], the NLP's geometry parameter."""
        return np.array([self.spacing, self.thickness, self.hole_length, self.hole_width])

    def check_column(self, column: ColumnGeometry, tray: int = 0) -> None:
        """Raise if the lower tray's manway reaches into the assumed solid landing region."""
        if tray + 1 >= column.n_trays:
            raise TrajoptError(f"{column.source}: tray {tray} has no tray below it")
        to_world = column.transform_manway_to_world(tray)
        yaw = math.atan2(to_world[1, 0], to_world[0, 0]) + YAW_TRANSITION_TO_MANWAY
        c, s = math.cos(yaw), math.sin(yaw)
        for corner in column.manway_vertices_in_world(tray + 1):
            d = corner - to_world[:2, 3]
            x = c * d[0] + s * d[1]
            if x > self.lower_plate_solid_from:
                raise TrajoptError(
                    f"{column.source}: the manway of tray {tray + 1} reaches x = {x:.3f} m in "
                    f"the transition frame of tray {tray}, inside the landing region assumed "
                    f"solid (x >= {self.lower_plate_solid_from} m)"
                )


def upper_plate_boxes(geometry: cs.SX | cs.MX) -> list[tuple[cs.SX, cs.SX]]:
    """(centre (3,), half sizes (3,)) [m] of the upper plate's four boxes.

    Args:
        geometry: ``[s, t, L, w]`` [m] (see :meth:`ManwayScene.as_vector`).
    """
    t, L, w = geometry[1], geometry[2], geometry[3]
    zc, zh = -t / 2, t / 2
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
