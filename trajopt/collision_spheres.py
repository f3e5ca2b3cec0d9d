"""The robot's collision spheres: a handful of balls that cover the trunk, legs and arm.

Each sphere is rigidly attached to a frame of the robot model. They over-approximate the
collision primitives of the URDF (trunk box 0.267 x 0.194 x 0.114 m, leg boxes, arm boxes
and the wheel cylinder) coarsely: the optimiser keeps every sphere ``margin`` clear of the
plates, the player's MuJoCo scene checks the real primitives.
"""

from __future__ import annotations

from dataclasses import dataclass

from models.robot_description import FOOT_RADIUS, LEG_NAMES, WHEEL_RADIUS


@dataclass(frozen=True, slots=True)
class CollisionSphere:
    """A ball attached to a robot frame.

    Attributes:
        name: unique name, e.g. ``"trunk_front_left"``.
        frame: the robot frame that carries it.
        offset: [m] centre in that frame.
        radius: [m] radius.
    """

    name: str
    frame: str
    offset: tuple[float, float, float]
    radius: float


# [m] radius of the six trunk balls. They reach up to 3 cm short of the box's corners,
# which the 2.5 cm collision margin almost covers: in MuJoCo a trunk corner grazes the far
# plate (0.04 mm) during rear_down. Fatter balls (0.075 m) made the NLP harder and the
# MuJoCo playback worse, so they stay 0.06 m until corner balls are added.
TRUNK_R = 0.06


def _trunk() -> list[CollisionSphere]:
    spheres = []
    for label, x in (("rear", -0.09), ("mid", 0.0), ("front", 0.09)):
        for side, y in (("left", 0.045), ("right", -0.045)):
            spheres.append(CollisionSphere(f"trunk_{label}_{side}", "trunk", (x, y, 0.0), TRUNK_R))
    return spheres


def _legs() -> list[CollisionSphere]:
    spheres = []
    for leg in LEG_NAMES:
        spheres += [
            CollisionSphere(f"{leg}_thigh", f"{leg}_thigh", (0.0, 0.0, -0.1), 0.035),
            CollisionSphere(f"{leg}_knee", f"{leg}_calf", (0.0, 0.0, 0.0), 0.03),
            CollisionSphere(f"{leg}_shin", f"{leg}_calf", (0.0, 0.0, -0.1), 0.02),
            CollisionSphere(f"{leg}_foot", f"{leg}_foot", (0.0, 0.0, 0.0), FOOT_RADIUS),
        ]
    return spheres


def _arm() -> list[CollisionSphere]:
    return [
        CollisionSphere("arm_turret", "arm_turret", (0.0, 0.0, 0.025), 0.05),
        CollisionSphere("arm_boom_inner", "arm_boom", (0.08, 0.0, 0.0), 0.03),
        CollisionSphere("arm_boom_outer", "arm_boom", (0.24, 0.0, 0.0), 0.03),
        CollisionSphere("arm_slider_mid", "arm_slider", (0.2, 0.0, 0.0), 0.025),
        CollisionSphere("arm_slider_tip", "arm_slider", (0.37, 0.0, 0.0), 0.025),
        CollisionSphere("arm_fork", "arm_fork", (0.06, 0.0, 0.0), 0.03),
        CollisionSphere("arm_wheel", "arm_wheel", (0.0, 0.0, 0.0), WHEEL_RADIUS),
    ]


COLLISION_SPHERES: tuple[CollisionSphere, ...] = (*_trunk(), *_legs(), *_arm())


def sphere_index(name: str) -> int:
    """Index of sphere ``name`` in :data:`COLLISION_SPHERES`."""
    for i, sphere in enumerate(COLLISION_SPHERES):
        if sphere.name == name:
            return i
    raise KeyError(f"no collision sphere named {name!r}")
