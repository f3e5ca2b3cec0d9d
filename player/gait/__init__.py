"""Quasi-static gait: swing order, footstep replanning, support triangles, swing cubics.

``FootstepPlanner.from_column(column, tray_index, robot)`` builds the planner (its leg
geometry from the ``models.robot_model.RobotModel``); at each phase start
``next_footstep(feet, base, yaw, nu)`` returns a :class:`FootstepPlan` whose ``swing`` is
sampled every tick.
"""

from player.gait.exceptions import GaitError
from player.gait.foothold_region import FootholdRegion
from player.gait.footstep_planner import FootstepPlan, FootstepPlanner
from player.gait.footstep_planner_config import FootstepPlannerConfig
from player.gait.gait_sequence import SWING_ORDER, GaitSequence
from player.gait.leg_geometry import LegGeometry
from player.gait.leg_reach import LegReach
from player.gait.support_triangle import SupportTriangle
from player.gait.swing_trajectory import SwingTrajectory

__all__ = [
    "SWING_ORDER",
    "FootholdRegion",
    "FootstepPlan",
    "FootstepPlanner",
    "FootstepPlannerConfig",
    "GaitError",
    "GaitSequence",
    "LegGeometry",
    "LegReach",
    "SupportTriangle",
    "SwingTrajectory",
]
