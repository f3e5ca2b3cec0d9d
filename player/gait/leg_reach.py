r"""``LegReach``: the kinematic reachability check and clamp of a foothold.

With the hip roll joint at :math:`p_h` (world, from the base pose and
:class:`~player.gait.leg_geometry.LegGeometry`), the foot centre at :math:`p_f`, and
:math:`(d_x, d_y, d_z) = R_z(\psi)^\top (p_f - p_h)` in the yawed base frame, the leg in
its plane spans :math:`d^2 = d_x^2 + d_y^2 + d_z^2 - o^2` (:math:`o` the hip offset). It
is reachable when

.. math::

    (\rho_{\min} \, d_{\min})^2 \le d^2 \le (\rho_{\max}\, d_{\max})^2,
    \qquad d_{\min,\max} = \sqrt{l_1^2 + l_2^2 + 2 l_1 l_2 \cos q_{\text{knee}}},

with the thigh and calf lengths :math:`l_1, l_2` and the knee bend at the ends of its
range (all read from the robot model, see :meth:`LegGeometry.from_robot_model`), and the
ratios :math:`\rho_{\max} \le 1 \le \rho_{\min}` as margins. The hip roll (for a foot
below the hip)

.. math::

    q_r = \operatorname{atan2}(d_y, -d_z) - \arcsin\left(o / \sqrt{d_y^2 + d_z^2}\right)

must stay within the fraction :math:`\rho_r` of its range :math:`\pm q_{\lim}`; at a fixed
hip height :math:`h = -d_z` the lateral offset is monotone in the roll,
:math:`d_y(q_r) = (o + h \sin q_r) / \cos q_r`, so this is a band
:math:`d_y(-\rho_r q_{\lim}) \le d_y \le d_y(\rho_r q_{\lim})`. The knee range gives an
annulus about the hip's ground projection, of outer radius
:math:`\sqrt{(\rho_{\max} d_{\max})^2 + o^2 - h^2}`. A target outside both is clamped:
lateral offset into the band, then radially onto the annulus (which keeps it in the
band, as the band holds 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from player.gait.exceptions import GaitError
from player.gait.leg_geometry import LegGeometry
from player.gait.point import Point

if TYPE_CHECKING:
    from models.robot_model import RobotModel


@dataclass(frozen=True, slots=True)
class LegReach:
    """Reachable footholds of each leg, for a flat base (roll = pitch = 0).

    Attributes:
        geometry: the leg dimensions (from the robot model: :meth:`from_robot_model`).
        max_extension_ratio: [-] rho_max, fraction of the longest leg span allowed.
        min_extension_ratio: [-] rho_min, multiple of the shortest span required.
        roll_ratio: [-] rho_r, fraction of the hip roll range allowed.
    """

    geometry: LegGeometry
    max_extension_ratio: float = 0.9
    min_extension_ratio: float = 1.25
    roll_ratio: float = 0.9

    def __post_init__(self) -> None:
        if not 0.0 < self.max_extension_ratio <= 1.0:
            raise GaitError("LegReach.max_extension_ratio: must be in (0, 1]")
        if self.min_extension_ratio < 1.0:
            raise GaitError("LegReach.min_extension_ratio: must be >= 1")
        if not 0.0 < self.roll_ratio <= 1.0:
            raise GaitError("LegReach.roll_ratio: must be in (0, 1]")

    @classmethod
    def from_robot_model(cls, robot: RobotModel) -> LegReach:
        """Reach of the legs of a ``models.robot_model.RobotModel``, default ratios."""
        return cls(LegGeometry.from_robot_model(robot))

    def _local(self, leg: int, foot_in_world, position_base_in_world, yaw: float):
        """(d_x, d_y, d_z) [m]: foot minus hip in the yawed base frame."""
        hip = self.hip_in_world(leg, position_base_in_world, yaw)
        dx, dy = float(foot_in_world[0]) - hip[0], float(foot_in_world[1]) - hip[1]
        c, s = math.cos(yaw), math.sin(yaw)
        return c * dx + s * dy, -s * dx + c * dy, float(foot_in_world[2]) - hip[2]

    def lateral_band(self, height: float, leg: int) -> tuple[float, float]:
        """[m] (lowest, highest) lateral offset d_y the roll range allows at a hip
        ``height`` [m] above the foot centre."""
        o = self.geometry.hip_offset[leg]
        limit = self.roll_ratio * self.geometry.hip_roll_limit
        return tuple((o + height * math.sin(q)) / math.cos(q) for q in (-limit, limit))  # type: ignore[return-value]

    def hip_roll(self, leg: int, foot_in_world, position_base_in_world, yaw: float) -> float:
        """[rad] hip roll putting the foot (below the hip) there; nan if too close."""
        _, dy, dz = self._local(leg, foot_in_world, position_base_in_world, yaw)
        rho = math.hypot(dy, dz)
        o = self.geometry.hip_offset[leg]
        if rho < abs(o):
            return math.nan
        return math.atan2(dy, -dz) - math.asin(o / rho)

    def hip_in_world(self, leg: int, position_base_in_world: np.ndarray, yaw: float) -> np.ndarray:
        """[m] (3,) hip roll joint of leg ``leg`` (FL, FR, RL, RR order) in the world."""
        hx, hy = self.geometry.hip_in_base[leg]
        c, s = math.cos(yaw), math.sin(yaw)
        p = np.asarray(position_base_in_world, dtype=float)
        return np.array([p[0] + c * hx - s * hy, p[1] + s * hx + c * hy, p[2]])

    def radii(self, height: float, leg: int) -> tuple[float, float]:
        """[m] (inner, outer) radii of the reachable annulus for a hip ``height`` [m] above
        the foot centre.

        Raises:
            GaitError: The hip is too high for the leg to reach the ground at all.
        """
        shortest, longest = self.geometry.leg_length_range()
        o2 = self.geometry.hip_offset[leg] ** 2
        outer2 = (self.max_extension_ratio * longest) ** 2 + o2 - height * height
        if outer2 <= 0.0:
            raise GaitError(
                f"LegReach: hip {height:.3f} m above the foothold is out of reach "
                f"(longest allowed leg span {self.max_extension_ratio * longest:.3f} m)"
            )
        inner2 = (self.min_extension_ratio * shortest) ** 2 + o2 - height * height
        return math.sqrt(max(inner2, 0.0)), math.sqrt(outer2)

    def is_reachable(
        self, leg: int, foot_in_world: Point, position_base_in_world: np.ndarray, yaw: float
    ) -> bool:
        """Whether the foot centre [m] (3,) is within the leg's margins."""
        dx, dy, dz = self._local(leg, foot_in_world, position_base_in_world, yaw)
        span2 = dx * dx + dy * dy + dz * dz - self.geometry.hip_offset[leg] ** 2
        shortest, longest = self.geometry.leg_length_range()
        if not (
            (self.min_extension_ratio * shortest) ** 2 - 1e-12
            <= span2
            <= (self.max_extension_ratio * longest) ** 2 + 1e-12
        ):
            return False
        roll = self.hip_roll(leg, foot_in_world, position_base_in_world, yaw)
        return abs(roll) <= self.roll_ratio * self.geometry.hip_roll_limit + 1e-12

    def clamp(
        self, leg: int, foot_in_world: Point, position_base_in_world: np.ndarray, yaw: float
    ) -> tuple[np.ndarray, bool]:
        """Reachable foot centre at the same height; (foot [m] (3,), was clamped)."""
        foot = np.array(foot_in_world, dtype=float)
        if self.is_reachable(leg, foot, position_base_in_world, yaw):
            return foot, False
        hip = self.hip_in_world(leg, position_base_in_world, yaw)
        height = hip[2] - foot[2]
        inner, outer = self.radii(height, leg)
        lowest, highest = self.lateral_band(height, leg)
        dx, dy, _ = self._local(leg, foot, position_base_in_world, yaw)
        dy = min(max(dy, lowest), highest)
        r = math.hypot(dx, dy)
        if r < 1e-12:  # straight under the hip: move outwards along the hip offset
            dx, dy, r = 0.0, math.copysign(1.0, self.geometry.hip_offset[leg]), 1.0
        radius = min(max(r, inner), outer)
        dx, dy = dx * radius / r, dy * radius / r
        c, s = math.cos(yaw), math.sin(yaw)
        foot[0], foot[1] = hip[0] + c * dx - s * dy, hip[1] + s * dx + c * dy
        return foot, True
