r"""``FootholdRegion``: where a foot may land on a tray, and the paper's replanning rules.

Safe set (world x-y): inside the tray circle shrunk by the foothold rim margin
:math:`\epsilon`, outside the manway rectangle grown by the buffer :math:`\beta` (the
paper's "red box"); both are :class:`~player.gait.FootstepPlannerConfig` fields:

.. math::

    \mathcal{S} = \{p : \|p - \bar x\| \le r_p - \epsilon\} \setminus
    \{p : |e_l^\top (p - \bar\varphi)| < L_l/2 + \beta,\;
          |e_s^\top (p - \bar\varphi)| < L_s/2 + \beta\}.

Replanning of a goal :math:`p^g` (paper section III-B):

1. in the grown box: moved to the nearest point outside it, i.e. across the face of least
   penetration, plus a small clearance;
2. outside the circle: scaled toward the tray centre,
   :math:`p^n = \bar x + \frac{r_p - \epsilon}{\|p^g - \bar x\|}(p^g - \bar x)`;
3. if rules 1-2 interact (a pull-in landing in the box, near where the box meets the
   circle) the result is the exact nearest point of :math:`\mathcal{S}`, from the
   candidates: the circle's radial projection, the four grown box edges and their
   intersections with the circle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from player.gait.exceptions import GaitError
from player.gait.footstep_planner_config import FootstepPlannerConfig
from player.gait.point import Point

if TYPE_CHECKING:
    from models.column import ColumnGeometry

_CLEARANCE = FootstepPlannerConfig().clearance  # [m] the value lives in FootstepPlannerConfig


@dataclass(frozen=True, slots=True)
class FootholdRegion:
    """The safe footholds of one tray (world frame).

    Attributes:
        tray_center_in_world: [m] (2,) tray centre.
        radius: [m] r_p - epsilon, the circle feet stay within (epsilon the foothold rim
            margin).
        manway_center_in_world: [m] (2,) manway centre.
        manway_yaw: [rad] world x to the manway's long side.
        half_length: [m] L_l / 2 + beta (beta the manway buffer).
        half_width: [m] L_s / 2 + beta.
        clearance: [m] extra distance a foot pushed out of the box is placed beyond it
            (default: :attr:`FootstepPlannerConfig.clearance`).
    """

    tray_center_in_world: tuple[float, float]
    radius: float
    manway_center_in_world: tuple[float, float]
    manway_yaw: float
    half_length: float
    half_width: float
    clearance: float = _CLEARANCE

    def __post_init__(self) -> None:
        for name in ("radius", "half_length", "half_width"):
            if not getattr(self, name) > 0.0:
                raise GaitError(f"FootholdRegion.{name}: must be positive")
        if self.clearance < 0.0:
            raise GaitError("FootholdRegion.clearance: must be >= 0")

    @classmethod
    def from_column(
        cls,
        column: ColumnGeometry,
        tray_index: int,
        foothold_rim_margin: float,
        manway_buffer: float,
        clearance: float = _CLEARANCE,
    ) -> FootholdRegion:
        """Region of tray ``tray_index`` of a ``models.column.ColumnGeometry``.

        Args:
            column: the column geometry.
            tray_index: the tray.
            foothold_rim_margin: [m] epsilon, distance the foot centres keep from the
                plate's edge (:attr:`FootstepPlannerConfig.foothold_rim_margin`).
            manway_buffer: [m] beta, growth of the manway on every side
                (:attr:`FootstepPlannerConfig.manway_buffer`).
            clearance: [m] see :attr:`clearance`.

        Raises:
            GaitError: The foothold rim margin leaves no tray, or the buffer is negative.
        """
        if not (math.isfinite(manway_buffer) and manway_buffer >= 0.0):
            raise GaitError(f"FootholdRegion: manway_buffer must be >= 0, got {manway_buffer}")
        radius = column.tray_radius - foothold_rim_margin
        if not (math.isfinite(radius) and radius > 0.0):
            raise GaitError(
                f"FootholdRegion: tray_radius {column.tray_radius} m minus foothold_rim_margin "
                f"{foothold_rim_margin} m must be positive"
            )
        manway = column.trays[tray_index].manway
        center = column.tray_center_in_world(tray_index)
        hole = column.manway_center_in_world(tray_index)
        return cls(
            (float(center[0]), float(center[1])),
            radius,
            (float(hole[0]), float(hole[1])),
            manway.yaw,
            manway.length / 2 + manway_buffer,
            manway.width / 2 + manway_buffer,
            clearance,
        )

    # ----------------------------------------------------------------- frames
    def _to_box(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.manway_yaw), math.sin(self.manway_yaw)
        dx, dy = x - self.manway_center_in_world[0], y - self.manway_center_in_world[1]
        return c * dx + s * dy, -s * dx + c * dy

    def _from_box(self, u: float, v: float) -> tuple[float, float]:
        c, s = math.cos(self.manway_yaw), math.sin(self.manway_yaw)
        return (
            self.manway_center_in_world[0] + c * u - s * v,
            self.manway_center_in_world[1] + s * u + c * v,
        )

    # ----------------------------------------------------------------- tests
    def in_manway_box(self, position_in_world: Point) -> bool:
        """Whether x-y [m] lies strictly inside the grown manway box."""
        u, v = self._to_box(float(position_in_world[0]), float(position_in_world[1]))
        return abs(u) < self.half_length and abs(v) < self.half_width

    def in_tray(self, position_in_world: Point) -> bool:
        """Whether x-y [m] lies within r_p - epsilon of the tray centre."""
        dx = float(position_in_world[0]) - self.tray_center_in_world[0]
        dy = float(position_in_world[1]) - self.tray_center_in_world[1]
        return math.hypot(dx, dy) <= self.radius * (1.0 + 1e-12)

    def contains(self, position_in_world: Point) -> bool:
        """Whether x-y [m] is a safe foothold."""
        return self.in_tray(position_in_world) and not self.in_manway_box(position_in_world)

    # ----------------------------------------------------------------- replanning
    def push_out_of_manway(self, x: float, y: float) -> tuple[float, float]:
        """Rule 1: nearest point just outside the grown box (the point if already out)."""
        u, v = self._to_box(x, y)
        depth_u, depth_v = self.half_length - abs(u), self.half_width - abs(v)
        if depth_u <= 0.0 or depth_v <= 0.0:
            return x, y
        if depth_u <= depth_v:
            u = math.copysign(self.half_length + self.clearance, u if u != 0.0 else 1.0)
        else:
            v = math.copysign(self.half_width + self.clearance, v if v != 0.0 else 1.0)
        return self._from_box(u, v)

    def pull_into_tray(self, x: float, y: float) -> tuple[float, float]:
        """Rule 2: the paper's radial scaling onto r_p - epsilon (the point if inside)."""
        cx, cy = self.tray_center_in_world
        distance = math.hypot(x - cx, y - cy)
        if distance <= self.radius:
            return x, y
        scale = self.radius / distance
        return cx + scale * (x - cx), cy + scale * (y - cy)

    def nearest_safe(self, x: float, y: float) -> tuple[float, float]:
        """Exact nearest safe point (box grown by the clearance, so strictly outside)."""
        if self.contains((x, y)):
            return x, y
        cx, cy = self.tray_center_in_world
        hl, hw = self.half_length + self.clearance, self.half_width + self.clearance
        candidates = [self.pull_into_tray(x, y)]
        u, v = self._to_box(x, y)
        cu, cv = self._to_box(cx, cy)
        for axis_value, span, along_u in ((hl, hw, True), (-hl, hw, True), (hw, hl, False),
                                          (-hw, hl, False)):  # fmt: skip
            # edge u = axis_value (|v| <= span) if along_u, else v = axis_value (|u| <= span)
            t = min(max(v if along_u else u, -span), span)
            candidates.append(
                self._from_box(axis_value, t) if along_u else self._from_box(t, axis_value)
            )
            offset = axis_value - (cu if along_u else cv)  # circle meets the edge's line
            half_chord2 = self.radius**2 - offset**2
            if half_chord2 >= 0.0:
                for sign in (-1.0, 1.0):
                    t = (cv if along_u else cu) + sign * math.sqrt(half_chord2)
                    if abs(t) <= span:
                        point = (axis_value, t) if along_u else (t, axis_value)
                        candidates.append(self._from_box(*point))
        best, best_distance = (cx, cy), math.inf
        for px, py in candidates:
            distance = math.hypot(px - x, py - y)
            inside_box = self.in_manway_box((px, py))
            if distance < best_distance and self.in_tray((px, py)) and not inside_box:
                best, best_distance = (px, py), distance
        if best_distance == math.inf:
            raise GaitError("FootholdRegion: no safe foothold on this tray (box covers it)")
        return best

    def replan(self, x: float, y: float) -> tuple[float, float, bool, bool]:
        """Apply rules 1-3 to a goal [m]; (x, y, moved out of manway, pulled into tray)."""
        px, py = self.push_out_of_manway(x, y)
        moved = (px, py) != (x, y)
        qx, qy = self.pull_into_tray(px, py)
        pulled = (qx, qy) != (px, py)
        if self.in_manway_box((qx, qy)):
            qx, qy = self.nearest_safe(x, y)
            moved = True
        return qx, qy, moved, pulled
