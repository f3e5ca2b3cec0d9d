"""``motion_clearance``: the intermediate motions checked against the plates, with the
transitions' collision balls.

The 87 balls of :data:`~trajopt.collision_spheres.COLLISION_SPHERES` (the cover every
transition is checked with) are kept ``margin`` clear of the solids around the manway, in
the transition frame (:mod:`trajopt.scene`): the upper plate's four boxes
(:func:`~trajopt.scene.upper_plate_boxes`) as the real 6 mm slab, the lower plate's
half-space, and the tray above the upper plate as a ceiling at ``spacing - thickness``
(solid over the motion's footprint: its manway is on the column's other side). The
transitions' NLP extends the near and side boxes down to the lower plate, as it never
goes back under the plate it leaves; the post-motions of *down* stand under it.
Exempt are the balls that may touch the plate a limb stands on
(:func:`~trajopt.collision_spheres.contact_balls`, and the fork's tip ball with the
wheel's, :data:`FORK_TIP_BALL`) while that limb is on the ground or within
``near_plate`` of the point it last stood on or next stands on (lifting off or landing).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from models import RobotModel
from trajopt.collision_spheres import COLLISION_SPHERES, contact_balls, sphere_index
from trajopt.exceptions import TrajoptError
from trajopt.export import rotate_base_and_forces
from trajopt.intermediate.contact_band import near_stand, stand_points
from trajopt.intermediate.sequence_problem import LIMBS
from trajopt.scene import PLATE_SOLIDS, YAW_TRANSITION_TO_MANWAY, ManwayScene, upper_plate_boxes

# the fork's last ball, 4 cm from the wheel's axle: on the upper plate the wheel rests
# too close in front of the arm's pivot for the fork to point down, and folded back it
# hangs at the wheel's height, its ball 1 cm above the plate and the fork itself 2.7 cm
FORK_TIP_BALL = "arm_fork_2"
_KNOT_CONTACT = {"wheel": "wheel", **{leg: f"{leg}_foot" for leg in LIMBS[1:]}}


def motion_clearance(
    robot: RobotModel,
    scene: ManwayScene,
    q: np.ndarray,
    grounded: list[frozenset[str]],
    margin: float = 0.01,
    near_plate: float = 0.035,
    name: str = "",
) -> float:
    """[m] the smallest clearance of a checked ball (beyond ``margin``) over the samples.

    Args:
        q: (N, nq) samples, manway frame.
        grounded: per sample, the limbs on the ground.

    Raises:
        TrajoptError: a ball comes closer than ``margin`` to a solid; names the sample, ball
            and solid.
    """
    q_transition, _ = rotate_base_and_forces(q, np.zeros((len(q), 5, 3)), -YAW_TRANSITION_TO_MANWAY)
    slab = np.array([scene.thickness, scene.thickness, scene.hole_length, scene.hole_width])
    boxes = [
        (np.asarray(c, dtype=float).ravel(), np.asarray(h, dtype=float).ravel())
        for c, h in upper_plate_boxes(slab, 0.0)
    ]
    exempt_by_limb = {
        limb: [sphere_index(n) for n in contact_balls(_KNOT_CONTACT[limb], COLLISION_SPHERES)]
        for limb in LIMBS
    }
    exempt_by_limb["wheel"].append(sphere_index(FORK_TIP_BALL))
    model = robot.model
    data = model.createData()
    frames = [model.getFrameId(s.frame) for s in COLLISION_SPHERES]
    offsets = np.array([s.offset for s in COLLISION_SPHERES])
    radii = np.array([s.radius for s in COLLISION_SPHERES])
    solids = (*PLATE_SOLIDS, "ceiling")
    ceiling = scene.spacing - scene.thickness
    points, before, after = stand_points(robot, q, grounded)
    worst = math.inf
    for k in range(len(q)):
        pin.framesForwardKinematics(model, data, q_transition[k])
        centres = np.array([data.oMf[f].act(o) for f, o in zip(frames, offsets, strict=True)])
        distance = np.empty((len(radii), len(solids)))
        for j, (centre, half) in enumerate(boxes):
            excess = np.maximum(np.abs(centres - centre) - half, 0.0)
            distance[:, j] = np.linalg.norm(excess, axis=1)
        distance[:, 4] = centres[:, 2] + scene.spacing
        distance[:, 5] = ceiling - centres[:, 2]
        distance -= (radii + margin)[:, None]
        exempt = np.zeros(len(radii), dtype=bool)
        for i, limb in enumerate(LIMBS):
            if limb in grounded[k] or near_stand(points, before, after, k, i, near_plate):
                exempt[exempt_by_limb[limb]] = True
        distance[exempt] = np.inf
        low = float(distance.min())
        if low < 0.0:
            ball, solid = np.unravel_index(int(np.argmin(distance)), distance.shape)
            raise TrajoptError(
                f"{name}: sample {k}: ball {COLLISION_SPHERES[ball].name} is within "
                f"{margin * 100:.0f} cm of the {solids[solid]} "
                + ("plate" if solid < 5 else "(the tray above)")
            )
        worst = min(worst, low)
    return worst
