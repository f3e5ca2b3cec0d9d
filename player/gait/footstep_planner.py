r"""``FootstepPlanner``: footholds of the quasi-static gait (paper section III-B).

Built once per tray from the column and the robot model (whose legs give the reach)::

    planner = FootstepPlanner.from_column(column, tray_index, robot)

then called once at the start of each phase (shift the body, then swing one leg)::

    plan = planner.next_footstep(positions_feet_in_world, position_base_in_world, yaw, nu)
    # shift the CoM over plan.body_shift_target_in_world, then, each tick of the swing:
    position, velocity, acceleration = plan.swing.sample(t)

For the leg :math:`i` next in :data:`~player.gait.gait_sequence.SWING_ORDER`, with the
safe-filtered base velocity :math:`\nu` (world, [m/s]), phase time
:math:`T_\phi = T_{shift} + T_{swing}` and stance time :math:`T_{st} = 4 T_\phi - T_{swing}`:

1. Body shift. :math:`\mathcal{T}` is the triangle of the three other feet and
   :math:`\mathcal{T}_m` it shrunk by the support margin :math:`m`. The base is to move
   toward :math:`\varphi + \nu T_\phi`; the body-shift target is the point of
   :math:`\mathcal{T}_m` nearest to it (the incentre if :math:`\mathcal{T}_m` is empty,
   flagged). The base holds there during the swing, so it is also the base at touchdown
   :math:`\varphi_{td}`.
2. Raibert heuristic. :math:`p^g = \varphi_{td} + R_z(\psi)\, n_i + k\, \nu\, T_{st}/2`, with
   :math:`n_i` the foot under the thigh joint in the base frame and gain :math:`k`.
3. Safety (:class:`~player.gait.foothold_region.FootholdRegion`): out of the manway box
   grown by the buffer :math:`\beta`, then the paper's scaling into :math:`r_p - \epsilon`
   (:math:`\epsilon` the foothold rim margin).
4. Reachability (:class:`~player.gait.leg_reach.LegReach`) at :math:`\varphi_{td}`: clamp
   onto the reachable annulus; if that breaks safety, the nearest safe point; if that is
   unreachable, the safe and reachable point nearest :math:`p^g` among samples of
   circles about the hip inside the annulus's outer circle, else the current foot
   (flagged). Safety always wins over reach.
5. The next phase's triangle (with this foot at its target) is checked for a positive
   margin (``next_support_margin``) so the following swing can be supported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from models.robot_description import LEG_NAMES
from player.gait.exceptions import GaitError
from player.gait.foothold_region import FootholdRegion
from player.gait.footstep_planner_config import FootstepPlannerConfig
from player.gait.gait_sequence import GaitSequence
from player.gait.leg_reach import LegReach
from player.gait.support_triangle import SupportTriangle
from player.gait.swing_trajectory import SwingTrajectory

if TYPE_CHECKING:
    from models.column import ColumnGeometry
    from models.robot_model import RobotModel

__all__ = ["FootstepPlan", "FootstepPlanner", "FootstepPlannerConfig"]


@dataclass(frozen=True, slots=True)
class FootstepPlan:
    """One phase of the gait (world frame).

    Attributes:
        leg: name of the swing leg (FL, FR, RL or RR).
        leg_index: its index in ``LEG_NAMES`` order (FL, FR, RL, RR).
        target_foot_in_world: [m] (3,) touchdown foot centre, safe.
        raibert_target_in_world: [m] (3,) Raibert target before any correction.
        body_shift_target_in_world: [m] (2,) where the CoM's ground projection must be
            before the lift and during the swing.
        support: triangle of the three stance feet.
        safe_support: ``support`` shrunk by the support margin (None if too small).
        swing: the swing trajectory from the current foot to the target.
        moved_out_of_manway: the target was moved out of the grown manway box.
        pulled_into_tray: the target was scaled back inside r_p - epsilon.
        clamped_to_reach: the target was moved for kinematic reach.
        kept_foot: no safe reachable foothold: the foot steps in place.
        next_support_margin: [m] inradius minus support margin of the next phase's
            triangle (with this foot at its target); negative means it is too small.
    """

    leg: str
    leg_index: int
    target_foot_in_world: np.ndarray
    raibert_target_in_world: np.ndarray
    body_shift_target_in_world: np.ndarray
    support: SupportTriangle
    safe_support: SupportTriangle | None
    swing: SwingTrajectory = field(repr=False)
    moved_out_of_manway: bool
    pulled_into_tray: bool
    clamped_to_reach: bool
    kept_foot: bool
    next_support_margin: float


class FootstepPlanner:
    """Plans each phase of the quasi-static gait on one tray.

    Attributes:
        region: the safe footholds of the tray.
        foot_height_in_world: [m] z of a foot centre standing on the tray.
        reach: the legs' reach (geometry from the robot model).
        config: the parameters.
        sequence: the swing order, at the next leg to swing.
    """

    def __init__(
        self,
        region: FootholdRegion,
        foot_height_in_world: float,
        reach: LegReach,
        config: FootstepPlannerConfig | None = None,
        first_leg: str = "FL",
    ) -> None:
        self.region = region
        self.foot_height_in_world = float(foot_height_in_world)
        self.reach = reach
        self.config = config if config is not None else FootstepPlannerConfig()
        self.sequence = GaitSequence(first_leg)

    @classmethod
    def from_column(
        cls,
        column: ColumnGeometry,
        tray_index: int,
        robot: RobotModel,
        config: FootstepPlannerConfig | None = None,
    ) -> FootstepPlanner:
        """Planner on tray ``tray_index`` of a ``models.column.ColumnGeometry``.

        Args:
            column: the column geometry.
            tray_index: the tray the robot walks on.
            robot: the ``models.robot_model.RobotModel`` whose legs set the reach, the
                nominal footholds and the foot radius (so the foot-centre height).
            config: the parameters (defaults if None).
        """
        config = config if config is not None else FootstepPlannerConfig()
        region = FootholdRegion.from_column(
            column, tray_index, config.foothold_rim_margin, config.manway_buffer, config.clearance
        )
        reach = LegReach.from_robot_model(robot)
        height = column.trays[tray_index].height + reach.geometry.foot_radius
        return cls(region, height, reach, config)

    def _reachable(self, leg: int, x: float, y: float, base: np.ndarray, yaw: float) -> bool:
        foot = (x, y, self.foot_height_in_world)
        return self.reach.is_reachable(leg, foot, base, yaw)

    def next_footstep(
        self,
        positions_feet_in_world: np.ndarray,
        position_base_in_world: np.ndarray,
        yaw_base: float,
        velocity_base_in_world: np.ndarray,
    ) -> FootstepPlan:
        """Plan the next phase and advance the swing sequence.

        Args:
            positions_feet_in_world: [m] (4, 3) foot centres, FL, FR, RL, RR.
            position_base_in_world: [m] (3,) base position.
            yaw_base: [rad] base yaw.
            velocity_base_in_world: [m/s] (2,) the safety filter's command nu.

        Returns:
            The plan; see :class:`FootstepPlan`.

        Raises:
            GaitError: An input has the wrong shape or is not finite.
        """
        feet = np.asarray(positions_feet_in_world, dtype=float)
        base = np.asarray(position_base_in_world, dtype=float)
        nu = np.asarray(velocity_base_in_world, dtype=float)
        if feet.shape != (4, 3) or base.shape != (3,) or nu.shape != (2,):
            raise GaitError(
                f"next_footstep: expected feet (4, 3), base (3,), nu (2,); got "
                f"{feet.shape}, {base.shape}, {nu.shape}"
            )
        # a sum is finite only if every term is (cheaper than np.all(np.isfinite(...)))
        if not math.isfinite(float(feet.sum()) + float(base.sum()) + float(nu.sum()) + yaw_base):
            raise GaitError("next_footstep: inputs must be finite")
        c = self.config
        leg = self.sequence.advance()
        i = LEG_NAMES.index(leg)
        stance = [k for k in range(4) if k != i]
        support = SupportTriangle(feet[stance, :2].copy())
        safe_support = support.shrunk(c.support_margin)
        preferred = base[:2] + nu * (c.shift_duration + c.swing_duration)
        shift = support.incentre if safe_support is None else safe_support.nearest_point(preferred)
        base_touchdown = np.array([shift[0], shift[1], base[2]])

        cos, sin = math.cos(yaw_base), math.sin(yaw_base)
        n = self.reach.geometry.nominal_foot_in_base(i)
        step = c.raibert_gain * nu * c.stance_duration / 2.0
        gx = shift[0] + cos * n[0] - sin * n[1] + step[0]
        gy = shift[1] + sin * n[0] + cos * n[1] + step[1]
        x, y, moved, pulled = self.region.replan(gx, gy)
        clamped = kept = False
        if not self._reachable(i, x, y, base_touchdown, yaw_base):
            clamped = True
            foot, _ = self.reach.clamp(
                i, (x, y, self.foot_height_in_world), base_touchdown, yaw_base
            )
            x, y = self.region.nearest_safe(float(foot[0]), float(foot[1]))
            if not self._reachable(i, x, y, base_touchdown, yaw_base):
                x, y, kept = self._fallback(i, feet[i], gx, gy, base_touchdown, yaw_base)
        target = np.array([x, y, self.foot_height_in_world])

        following = LEG_NAMES.index(self.sequence.next_leg)
        after = feet[:, :2].copy()
        after[i] = target[:2]
        next_support = SupportTriangle(after[[k for k in range(4) if k != following]])
        return FootstepPlan(
            leg=leg,
            leg_index=i,
            target_foot_in_world=target,
            raibert_target_in_world=np.array([gx, gy, self.foot_height_in_world]),
            body_shift_target_in_world=np.asarray(shift, dtype=float),
            support=support,
            safe_support=safe_support,
            swing=SwingTrajectory(feet[i], target, c.swing_duration, c.apex_height),
            moved_out_of_manway=moved,
            pulled_into_tray=pulled,
            clamped_to_reach=clamped,
            kept_foot=kept,
            next_support_margin=next_support.inradius - c.support_margin,
        )

    def _fallback(
        self, leg: int, foot: np.ndarray, gx: float, gy: float, base: np.ndarray, yaw: float
    ) -> tuple[float, float, bool]:
        """Safe and reachable point nearest the goal on the reach circle, else the foot."""
        hip = self.reach.hip_in_world(leg, base, yaw)
        _, outer = self.reach.radii(hip[2] - self.foot_height_in_world, leg)
        samples, ratios = self.config.fallback_samples, self.config.fallback_radius_ratios
        best, best_distance = None, math.inf
        for k in range(samples):
            for ratio in ratios:
                radius = ratio * outer
                angle = 2.0 * math.pi * k / samples
                x, y = hip[0] + radius * math.cos(angle), hip[1] + radius * math.sin(angle)
                distance = math.hypot(x - gx, y - gy)
                if (distance < best_distance and self.region.contains((x, y))
                        and self._reachable(leg, x, y, base, yaw)):  # fmt: skip
                    best, best_distance = (x, y), distance
        if best is not None:
            return best[0], best[1], False
        x, y = float(foot[0]), float(foot[1])
        if self.region.contains((x, y)):
            return x, y, True
        x, y = self.region.nearest_safe(gx, gy)  # safety over reach
        return x, y, True
