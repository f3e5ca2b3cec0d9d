"""The robot's collision spheres: 87 balls that cover the trunk, hips, legs and arm.

Two covers: :data:`COLLISION_SPHERES`, the one every library trajectory is checked
against, and :data:`ROUGH_SPHERES`, 33 balls along the links' axes that leave up to
14 cm of the robot uncovered. The rough cover gives the first, easier solves (the
keyframes and a first collocation); the fine one then refines their result, which it
could not reach from a constant guess (``docs/trajopt-tuning.md``).

Each sphere is rigidly attached to a frame of the robot model. They over-approximate the
collision primitives of the URDF (trunk box 0.267 x 0.194 x 0.114 m, hip cylinders, leg
boxes, arm boxes and the wheel cylinder): the optimiser keeps every sphere ``margin``
clear of the plates, the player's MuJoCo scene checks the real primitives. The trunk,
hips, legs and arm are covered to within 1 cm (tests/trajopt/test_collision_spheres.py),
well inside the 2.5 cm margin."""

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


TRUNK_HALF_SIZES = (0.1335, 0.097, 0.057)  # [m] half sizes of the URDF's trunk collision box
TRUNK_GRID = (4, 3, 2)  # [-] trunk balls along x, y, z: one per cell of the box
# [-] trunk ball radius over its cell's half diagonal. 1 would cover the box exactly but
# reach 3.7 cm beyond its faces; 0.85 leaves at most 8 mm of the box's surface uncovered
# (inside the 2.5 cm collision margin) and reaches at most 1.8 cm beyond a face. A grid,
# not a row of balls along the axis, so that the box's corners and edges are covered too
# (docs/trajopt-tuning.md).
TRUNK_RADIUS_FACTOR = 0.85


def _trunk() -> list[CollisionSphere]:
    half_cell = [h / n for h, n in zip(TRUNK_HALF_SIZES, TRUNK_GRID, strict=True)]
    radius = TRUNK_RADIUS_FACTOR * sum(c * c for c in half_cell) ** 0.5
    centres = [
        [-h + c * (2 * k + 1) for k in range(n)]
        for h, c, n in zip(TRUNK_HALF_SIZES, half_cell, TRUNK_GRID, strict=True)
    ]
    spheres = []
    for i, x in enumerate(centres[0]):
        for j, y in enumerate(centres[1]):
            for k, z in enumerate(centres[2]):
                name = f"trunk_{i}{j}{k}"
                spheres.append(CollisionSphere(name, "trunk", (x, y, z), radius))
    return spheres


# [m] along each leg segment's -z axis, the ball centres and radii. The thigh box
# (0.2 x 0.024 x 0.034 m) and the calf box (0.2 x 0.016 x 0.016 m) hang 0.2 m below their
# joints; balls every 5 cm leave at most 7 mm of them uncovered (inside the collision
# margin; docs/trajopt-tuning.md). The hip ball covers the hip cylinder (radius 0.046 m),
# the first thigh ball the shoulder's.
HIP_R = 0.05
# [m] the foot ball: the foot sphere grown by 1.5 cm. The foot ends the chain and carries
# the largest tracking error (base error plus the leg's), so it keeps more clearance than
# the collision margin alone (docs/trajopt-tuning.md).
FOOT_BALL_R = FOOT_RADIUS + 0.015
THIGH_BALLS = ((0.0, 0.04), (-0.05, 0.03), (-0.1, 0.03), (-0.15, 0.03))
CALF_BALLS = ((0.0, 0.03), (-0.05, 0.02), (-0.1, 0.02), (-0.15, 0.02))


def _legs() -> list[CollisionSphere]:
    spheres = []
    for leg in LEG_NAMES:
        spheres.append(CollisionSphere(f"{leg}_hip", f"{leg}_hip", (0.0, 0.0, 0.0), HIP_R))
        for segment, balls in (("thigh", THIGH_BALLS), ("calf", CALF_BALLS)):
            for i, (z, radius) in enumerate(balls):
                name = f"{leg}_{segment}_{i}"
                spheres.append(CollisionSphere(name, f"{leg}_{segment}", (0.0, 0.0, z), radius))
        foot = CollisionSphere(f"{leg}_foot", f"{leg}_foot", (0.0, 0.0, 0.0), FOOT_BALL_R)
        spheres.append(foot)
    return spheres


# Arm boxes along their frame's x axis: (frame, first and last ball centre [m], balls,
# radius [m]), balls every 4 cm; each leaves at most 4 mm of its box (boom 0.35 x 0.045 x
# 0.045 m from x = -0.015 m, slider 0.33 x 0.03 x 0.03 m from x = 0.035 m, fork
# 0.12 x 0.05 x 0.03 m from x = 0) uncovered. The fork's tip, around the wheel's axle, is
# covered by the wheel ball: a fork ball there could not clear the plate the wheel rolls on.
ARM_CHAINS = (
    ("arm_boom", -0.005, 0.315, 9, 0.035),
    ("arm_slider", 0.045, 0.365, 9, 0.025),
    ("arm_fork", 0.0, 0.08, 3, 0.032),
)
TURRET_R = 0.055  # [m] the turret box 0.08 x 0.08 x 0.05 m, 7 mm of it uncovered


def _arm() -> list[CollisionSphere]:
    spheres = [CollisionSphere("arm_turret", "arm_turret", (0.0, 0.0, 0.025), TURRET_R)]
    for frame, first, last, n, radius in ARM_CHAINS:
        for i in range(n):
            x = first + (last - first) * i / (n - 1)
            spheres.append(CollisionSphere(f"{frame}_{i}", frame, (x, 0.0, 0.0), radius))
    spheres.append(CollisionSphere("arm_wheel", "arm_wheel", (0.0, 0.0, 0.0), WHEEL_RADIUS))
    return spheres


COLLISION_SPHERES: tuple[CollisionSphere, ...] = (*_trunk(), *_legs(), *_arm())


def _rough() -> list[CollisionSphere]:
    spheres = []
    for label, x in (("rear", -0.09), ("mid", 0.0), ("front", 0.09)):
        for side, y in (("left", 0.045), ("right", -0.045)):
            spheres.append(CollisionSphere(f"trunk_{label}_{side}", "trunk", (x, y, 0.0), 0.06))
    for leg in LEG_NAMES:
        spheres += [
            CollisionSphere(f"{leg}_thigh", f"{leg}_thigh", (0.0, 0.0, -0.1), 0.035),
            CollisionSphere(f"{leg}_knee", f"{leg}_calf", (0.0, 0.0, 0.0), 0.03),
            CollisionSphere(f"{leg}_shin", f"{leg}_calf", (0.0, 0.0, -0.1), 0.02),
            CollisionSphere(f"{leg}_foot", f"{leg}_foot", (0.0, 0.0, 0.0), FOOT_RADIUS),
        ]
    return spheres + [
        CollisionSphere("arm_turret", "arm_turret", (0.0, 0.0, 0.025), 0.05),
        CollisionSphere("arm_boom_inner", "arm_boom", (0.08, 0.0, 0.0), 0.03),
        CollisionSphere("arm_boom_outer", "arm_boom", (0.24, 0.0, 0.0), 0.03),
        CollisionSphere("arm_slider_mid", "arm_slider", (0.2, 0.0, 0.0), 0.025),
        CollisionSphere("arm_slider_tip", "arm_slider", (0.37, 0.0, 0.0), 0.025),
        CollisionSphere("arm_fork", "arm_fork", (0.06, 0.0, 0.0), 0.03),
        CollisionSphere("arm_wheel", "arm_wheel", (0.0, 0.0, 0.0), WHEEL_RADIUS),
    ]


ROUGH_SPHERES: tuple[CollisionSphere, ...] = tuple(_rough())
COVERS: dict[str, tuple[CollisionSphere, ...]] = {
    "fine": COLLISION_SPHERES,
    "rough": ROUGH_SPHERES,
}


def contact_balls(contact: str, spheres: tuple[CollisionSphere, ...]) -> tuple[str, ...]:
    """Names of the balls of ``spheres`` that may touch the plate ``contact`` stands on.

    The contact's own ball (the foot, or the wheel for ``"wheel"``), and for a foot the
    calf ball next to it: 5 cm above the foot's centre, it is within the collision margin
    of the plate whenever the calf leans more than 60 deg from the vertical.
    """
    if contact == "wheel":
        candidates: tuple[str, ...] = ("arm_wheel",)
    else:
        leg = contact.removesuffix("_foot")
        candidates = (contact, f"{leg}_calf_{len(CALF_BALLS) - 1}")
    names = {s.name for s in spheres}
    return tuple(n for n in candidates if n in names)


def sphere_index(name: str, spheres: tuple[CollisionSphere, ...] = COLLISION_SPHERES) -> int:
    """Index of sphere ``name`` in ``spheres``."""
    for i, sphere in enumerate(spheres):
        if sphere.name == name:
            return i
    raise KeyError(f"no collision sphere named {name!r}")
