"""``LegGeometry``: the A1 leg dimensions the footstep planner needs (base frame, SI).

Defaults are the A1's, as in its URDF (example-robot-data); :meth:`LegGeometry.from_robot_model`
reads the same numbers from the pinocchio model and a test checks they agree.
Leg order is ``models.robot_description.LEG_NAMES``: FL, FR, RL, RR.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from player.gait.exceptions import GaitError


@dataclass(frozen=True, slots=True)
class LegGeometry:
    """Kinematic dimensions of the four legs.

    Attributes:
        hip_in_base: [m] (x, y) of each hip (roll) joint in the base frame, FL, FR, RL, RR.
        hip_offset: [m] lateral offset from the hip roll joint to the thigh joint (signed:
            + for left legs).
        thigh_length: [m] thigh joint to knee.
        calf_length: [m] knee to foot centre.
        knee_min: [rad] smallest knee bend |q_calf| (the calf joint's upper limit is -0.916).
        knee_max: [rad] largest knee bend.
        foot_radius: [m] radius of the foot sphere.
        hip_roll_limit: [rad] symmetric range of the hip (roll) joint.
    """

    hip_in_base: tuple[tuple[float, float], ...] = (
        (0.1805, 0.047),
        (0.1805, -0.047),
        (-0.1805, 0.047),
        (-0.1805, -0.047),
    )
    hip_offset: tuple[float, ...] = (0.0838, -0.0838, 0.0838, -0.0838)
    thigh_length: float = 0.2
    calf_length: float = 0.2
    knee_min: float = 0.9162978572970231
    knee_max: float = 2.6965336943312392
    foot_radius: float = 0.02
    hip_roll_limit: float = 0.8028514559173915

    def __post_init__(self) -> None:
        if len(self.hip_in_base) != 4 or len(self.hip_offset) != 4:
            raise GaitError("LegGeometry.hip_in_base/hip_offset: need one entry per leg (4)")
        if not (self.thigh_length > 0.0 and self.calf_length > 0.0):
            raise GaitError("LegGeometry.thigh_length/calf_length: must be positive")
        if not 0.0 <= self.knee_min < self.knee_max <= math.pi:
            raise GaitError("LegGeometry.knee_min/knee_max: need 0 <= min < max <= pi")

    def leg_length_range(self) -> tuple[float, float]:
        """[m] (shortest, longest) thigh-joint-to-foot distance the knee range allows."""
        a, b = self.thigh_length, self.calf_length

        def span(bend: float) -> float:
            return math.sqrt(a * a + b * b + 2.0 * a * b * math.cos(bend))

        return span(self.knee_max), span(self.knee_min)

    def nominal_foot_in_base(self, leg: int) -> np.ndarray:
        """[m] (2,) foot x-y under the thigh joint (hip + lateral offset), base frame."""
        x, y = self.hip_in_base[leg]
        return np.array([x, y + self.hip_offset[leg]])

    @classmethod
    def from_robot_model(cls, robot) -> LegGeometry:
        """Read the dimensions from a ``models.RobotModel`` (pinocchio joint placements)."""
        from models import robot_description as rd

        model = robot.model
        hips, offsets = [], []
        thigh = calf = 0.0
        for leg in rd.LEG_NAMES:
            hip = model.jointPlacements[model.getJointId(f"{leg}_hip_joint")].translation
            offset = model.jointPlacements[model.getJointId(f"{leg}_thigh_joint")].translation
            knee = model.jointPlacements[model.getJointId(f"{leg}_calf_joint")].translation
            foot = model.frames[model.getFrameId(f"{leg}_foot")].placement.translation
            hips.append((float(hip[0]), float(hip[1])))
            offsets.append(float(offset[1]))
            thigh, calf = float(np.linalg.norm(knee)), float(np.linalg.norm(foot))
        hip_id = model.joints[model.getJointId(f"{rd.LEG_NAMES[0]}_hip_joint")].idx_q
        calf_id = model.joints[model.getJointId(f"{rd.LEG_NAMES[0]}_calf_joint")].idx_q
        lower, upper = model.lowerPositionLimit[calf_id], model.upperPositionLimit[calf_id]
        return cls(
            hip_in_base=tuple(hips),
            hip_offset=tuple(offsets),
            thigh_length=thigh,
            calf_length=calf,
            knee_min=float(min(abs(lower), abs(upper))),
            knee_max=float(max(abs(lower), abs(upper))),
            foot_radius=rd.FOOT_RADIUS,
            hip_roll_limit=float(model.upperPositionLimit[hip_id]),
        )
