"""``LegGeometry``: the leg dimensions the footstep planner needs (base frame, SI).

There are no defaults: :meth:`LegGeometry.from_robot_model` reads every number from the
robot model (pinocchio joint placements and limits, the foot spheres of the collision
model), so the planner's geometry is the robot's and nothing is retyped here.
Leg order is ``models.robot_description.LEG_NAMES``: FL, FR, RL, RR.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from models.robot_description import LEG_NAMES
from player.gait.exceptions import GaitError

if TYPE_CHECKING:
    from models.robot_model import RobotModel

_SAME_TOLERANCE = 1e-9  # [m or rad] legs whose numbers differ by more are not one geometry


@dataclass(frozen=True, slots=True)
class LegGeometry:
    """Kinematic dimensions of the four legs.

    Attributes:
        hip_in_base: [m] (x, y) of each hip (roll) joint in the base frame, FL, FR, RL, RR.
        hip_offset: [m] lateral offset from the hip roll joint to the thigh joint (signed:
            + for left legs).
        thigh_length: [m] thigh joint to knee.
        calf_length: [m] knee to foot centre.
        knee_min: [rad] smallest knee bend |q_calf| the calf joint's limits allow.
        knee_max: [rad] largest knee bend.
        foot_radius: [m] radius of the foot sphere.
        hip_roll_limit: [rad] symmetric range of the hip (roll) joint.
    """

    hip_in_base: tuple[tuple[float, float], ...]
    hip_offset: tuple[float, ...]
    thigh_length: float
    calf_length: float
    knee_min: float
    knee_max: float
    foot_radius: float
    hip_roll_limit: float

    def __post_init__(self) -> None:
        if len(self.hip_in_base) != 4 or len(self.hip_offset) != 4:
            raise GaitError("LegGeometry.hip_in_base/hip_offset: need one entry per leg (4)")
        if not (self.thigh_length > 0.0 and self.calf_length > 0.0):
            raise GaitError("LegGeometry.thigh_length/calf_length: must be positive")
        if not 0.0 <= self.knee_min < self.knee_max <= math.pi:
            raise GaitError("LegGeometry.knee_min/knee_max: need 0 <= min < max <= pi")
        if not self.foot_radius >= 0.0:
            raise GaitError(f"LegGeometry.foot_radius: must be >= 0, got {self.foot_radius}")
        if not 0.0 < self.hip_roll_limit <= math.pi:
            raise GaitError(
                f"LegGeometry.hip_roll_limit: must be in (0, pi], got {self.hip_roll_limit}"
            )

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
    def from_robot_model(cls, robot: RobotModel) -> LegGeometry:
        """Read the dimensions from a ``models.robot_model.RobotModel``.

        Hips, thigh offsets and link lengths are the pinocchio joint placements (hip in the
        trunk, thigh in the hip, knee in the thigh, foot frame in the calf); the knee and
        hip roll ranges are the joint limits; the foot radius is the collision sphere on
        each foot frame.

        Raises:
            GaitError: The model lacks a leg joint or foot sphere, a thigh joint is not
                purely laterally offset, or the legs' lengths or limits differ.
        """
        model = robot.model

        def joint(name: str) -> int:
            if not model.existJointName(name):
                raise GaitError(f"LegGeometry.from_robot_model: no joint {name!r} in the model")
            return model.getJointId(name)

        def limits(joint_id: int) -> tuple[float, float]:
            i = model.joints[joint_id].idx_q
            return float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])

        hips, offsets, per_leg = [], [], []
        for leg in LEG_NAMES:
            hip_id, thigh_id = joint(f"{leg}_hip_joint"), joint(f"{leg}_thigh_joint")
            calf_id = joint(f"{leg}_calf_joint")
            foot_name = f"{leg}_foot"
            if not model.existFrame(foot_name):
                raise GaitError(f"LegGeometry.from_robot_model: no frame {foot_name!r}")
            foot_id = model.getFrameId(foot_name)
            hip = model.jointPlacements[hip_id].translation
            offset = model.jointPlacements[thigh_id].translation
            if abs(offset[0]) > _SAME_TOLERANCE or abs(offset[2]) > _SAME_TOLERANCE:
                raise GaitError(
                    f"LegGeometry.from_robot_model: {leg}_thigh_joint is not purely lateral "
                    f"from the hip (offset {offset})"
                )
            knee_lower, knee_upper = limits(calf_id)
            bends = (abs(knee_lower), abs(knee_upper))
            knee_min = 0.0 if knee_lower <= 0.0 <= knee_upper else min(bends)
            roll_lower, roll_upper = limits(hip_id)
            knee = model.jointPlacements[calf_id].translation  # in the thigh joint's frame
            foot = model.frames[foot_id].placement.translation  # in the calf joint's frame
            hips.append((float(hip[0]), float(hip[1])))
            offsets.append(float(offset[1]))
            per_leg.append(
                {
                    "thigh_length": float(np.linalg.norm(knee)),
                    "calf_length": float(np.linalg.norm(foot)),
                    "knee_min": knee_min,
                    "knee_max": max(bends),
                    "foot_radius": _foot_sphere_radius(robot, foot_id, foot_name),
                    "hip_roll_limit": min(-roll_lower, roll_upper),
                }
            )
        for name, value in per_leg[0].items():
            if any(abs(other[name] - value) > _SAME_TOLERANCE for other in per_leg[1:]):
                raise GaitError(
                    f"LegGeometry.from_robot_model: {name} differs between the legs "
                    f"({[other[name] for other in per_leg]})"
                )
        return cls(hip_in_base=tuple(hips), hip_offset=tuple(offsets), **per_leg[0])


def _foot_sphere_radius(robot: RobotModel, foot_id: int, foot_name: str) -> float:
    """[m] radius of the collision sphere attached to the foot frame ``foot_id``."""
    for geometry in robot.collision_model.geometryObjects:
        if geometry.parentFrame == foot_id and type(geometry.geometry).__name__ == "Sphere":
            return float(geometry.geometry.radius)
    raise GaitError(f"LegGeometry.from_robot_model: no collision sphere on frame {foot_name!r}")
