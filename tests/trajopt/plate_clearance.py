r"""Clearance of the collision balls from the NLP's plate solids, with pinocchio and numpy.

The solids, in the transition frame (:mod:`trajopt.scene`), with s the tray spacing, t the
plate thickness, L and w the hole's length and width and E = ``EXTENT``: the upper plate's
near box (``x in [-w/2 - E, -w/2]``) and side boxes (``|x| <= w/2``, ``|y| in [L/2, L/2 +
E]``) from its top down to the lower plate (``z in [-s, 0]``), its far box
(``x in [w/2, w/2 + E]``) from its underside up to the far wall (``z in [-t, far_wall]``),
and the lower plate, the half-space ``z <= -s``. They hold the column's real plates
around the manway. The NLP keeps a ball of radius r centred at p ``m`` clear of each as

.. math::

    d(p, \mathrm{box})^2 - (r + m)^2 \ge 0, \qquad p_z + s - (r + m) \ge 0,

rows in [m^2] and [m]; :func:`check_point_clearances` evaluates them at the NLP's check
points: each knot and, inside each interval, ``checks`` points at the fractions
``k / (checks + 1)`` of the way to the next knot, positions and joints linear, the
quaternion normalised (:func:`trajopt.collocation.check_configuration`). A contact's balls
(:func:`trajopt.collision_spheres.contact_balls`) are exempt from the solid its contact
stands on (the near box for the upper plate, the lower plate), as in the NLP: at a knot
where the contact touches, inside an interval where it touches at both ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import RobotModel
from trajopt.collision_spheres import COLLISION_SPHERES, contact_balls
from trajopt.scene import EXTENT, ManwayScene

SOLIDS = ("near", "far", "left", "right", "lower")
SOLID_OF_PLATE = {"upper": "near", "lower": "lower"}  # the solid a contact stands on
Touching = set[tuple[str, str]]  # (trajopt contact, plate) pairs touching at one knot


@dataclass(frozen=True, slots=True)
class Clearance:
    """How far one ball is from one solid at one check point.

    Attributes:
        clearance: [m] distance from the solid minus radius and margin (< 0: too close).
        row: the NLP's row, [m^2] for the boxes and [m] for the lower plate (>= 0 holds).
        ball: collision ball name.
        solid: one of :data:`SOLIDS`.
        time: [s] of the check point.
    """

    clearance: float
    row: float
    ball: str
    solid: str
    time: float

    def __str__(self) -> str:
        return (
            f"{self.ball} vs {self.solid}: {self.clearance * 1e3:+.4f} mm "
            f"(row {self.row:+.2e}) at t = {self.time:.3f} s"
        )


def solid_boxes(scene: ManwayScene, far_wall: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(low corner, high corner) [m] of the upper plate's four boxes, transition frame."""
    s, t, L, w = scene.as_vector()
    boxes = {
        "near": ((-w / 2 - EXTENT, -EXTENT, -s), (-w / 2, EXTENT, 0.0)),
        "far": ((w / 2, -EXTENT, -t), (w / 2 + EXTENT, EXTENT, far_wall)),
        "left": ((-w / 2, L / 2, -s), (w / 2, L / 2 + EXTENT, 0.0)),
        "right": ((-w / 2, -L / 2 - EXTENT, -s), (w / 2, -L / 2, 0.0)),
    }
    return {k: (np.array(low), np.array(high)) for k, (low, high) in boxes.items()}


def interpolate(q0: np.ndarray, q1: np.ndarray, fraction: float) -> np.ndarray:
    """The NLP's configuration ``fraction`` of the way from ``q0`` to ``q1``."""
    q = (1.0 - fraction) * q0 + fraction * q1
    q[3:7] /= np.linalg.norm(q[3:7])
    return q


def check_points(n_knots: int, checks: int) -> list[tuple[int, int]]:
    """(knot j, k): k = 0 the knot itself, k = 1..checks inside (j, j + 1)."""
    return [(j, k) for j in range(n_knots) for k in range(checks + 1 if j + 1 < n_knots else 1)]


def check_point_clearances(
    robot: RobotModel,
    q: np.ndarray,
    t: np.ndarray,
    touching: list[Touching],
    scene: ManwayScene,
    margin: float,
    checks: int,
    far_wall: float,
    transform_to_transition: np.ndarray | None = None,
) -> list[Clearance]:
    """The worst clearance of each (ball, solid) pair the NLP constrains, least clear first.

    Args:
        robot: the robot model.
        q: (N, nq) configurations at the knots.
        t: (N,) [s] knot times.
        touching: per knot, the (contact, plate) pairs touching there (trajopt names:
            ``"FL_foot"``.. ``"wheel"``; ``"upper"`` or ``"lower"``).
        scene: the plates.
        margin: [m] the NLP's collision margin.
        checks: the NLP's check points inside each interval.
        far_wall: [m] how far the far box rises above the plate.
        transform_to_transition: (4, 4) from the frame of ``q`` to the transition frame
            (default: ``q`` is in the transition frame).
    """
    T = np.eye(4) if transform_to_transition is None else transform_to_transition
    data = robot.model.createData()
    frames = [robot.frame_id(b.frame) for b in COLLISION_SPHERES]
    offsets = np.array([b.offset for b in COLLISION_SPHERES])
    clear = np.array([b.radius for b in COLLISION_SPHERES]) + margin
    names = [b.name for b in COLLISION_SPHERES]
    boxes = solid_boxes(scene, far_wall)
    worst: dict[tuple[str, str], Clearance] = {}
    for j, k in check_points(len(t), checks):
        fraction = k / (checks + 1)
        q_check = q[j] if k == 0 else interpolate(q[j], q[j + 1], fraction)
        time = float(t[j]) if k == 0 else float((1 - fraction) * t[j] + fraction * t[j + 1])
        touch = touching[j] if k == 0 else touching[j] & touching[j + 1]
        exempt = {
            (ball, SOLID_OF_PLATE[plate])
            for contact, plate in touch
            for ball in contact_balls(contact, COLLISION_SPHERES)
        }
        pin.framesForwardKinematics(robot.model, data, q_check)
        centres = np.array(
            [
                data.oMf[f].rotation @ o + data.oMf[f].translation
                for f, o in zip(frames, offsets, strict=True)
            ]
        )
        centres = centres @ T[:3, :3].T + T[:3, 3]
        for solid in SOLIDS:
            if solid == "lower":
                distance = centres[:, 2] + scene.spacing
                rows = distance - clear
            else:
                low, high = boxes[solid]
                distance = np.linalg.norm(centres - np.clip(centres, low, high), axis=1)
                rows = distance**2 - clear**2
            for i, name in enumerate(names):
                if (name, solid) in exempt:
                    continue
                found = Clearance(float(distance[i] - clear[i]), float(rows[i]), name, solid, time)
                if (name, solid) not in worst or found.row < worst[(name, solid)].row:
                    worst[(name, solid)] = found
    return sorted(worst.values(), key=lambda c: c.clearance)
