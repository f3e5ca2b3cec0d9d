"""From a :class:`TransitionSolution` (transition frame) to a library ``Trajectory``.

The transition frame is the manway frame turned by ``YAW_TRANSITION_TO_MANWAY`` about z
(see :mod:`trajopt.scene`); with ``R = R_z(yaw)``, each knot's base position becomes
``R p``, its quaternion ``quat(R) * quat``, each contact force ``R f``; ``v`` (base twist in
the base frame), joint positions and torques are unchanged.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import library
from models import ColumnGeometry, RobotModel
from trajopt.scene import YAW_TRANSITION_TO_MANWAY
from trajopt.solution import TransitionSolution
from trajopt.transitions import TransitionSpec

LIBRARY_CONTACT_BY_NAME = {"wheel": "wheel_contact"}  # trajopt name -> library name


def rotate_base_and_forces(
    q: np.ndarray, forces: np.ndarray, yaw: float
) -> tuple[np.ndarray, np.ndarray]:
    """Knots ``q`` (N, nq) and ``forces`` (N, 5, 3) [N] turned by ``yaw`` [rad] about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    turn = pin.Quaternion(R)
    q_out = q.copy()
    q_out[:, 0:3] = q[:, 0:3] @ R.T
    for j in range(q.shape[0]):
        quat = turn * pin.Quaternion(q[j, 6], q[j, 3], q[j, 4], q[j, 5])
        quat.normalize()
        q_out[j, 3:7] = quat.coeffs()
    return q_out, forces @ R.T


def to_trajectory(
    solution: TransitionSolution,
    spec: TransitionSpec,
    robot: RobotModel,
    column: ColumnGeometry,
    notes: str = "",
) -> library.Trajectory:
    """The library trajectory (manway frame) of a solved transition."""
    q, forces = rotate_base_and_forces(solution.q, solution.forces, YAW_TRANSITION_TO_MANWAY)
    schedule = library.ContactSchedule(
        phases=tuple(
            library.ContactPhase(
                float(start),
                float(end),
                frozenset(LIBRARY_CONTACT_BY_NAME.get(c, c) for c in phase.active),
            )
            for phase, (start, end) in zip(solution.phases, solution.phase_times, strict=True)
        )
    )
    metadata = library.TrajectoryMetadata.stamp(
        name=spec.name,
        kind=spec.kind,
        robot_hash=robot.content_hash,
        column=column,
        solver=solution.report,
        notes=notes,
    )
    return library.Trajectory(
        metadata,
        np.ascontiguousarray(solution.t, dtype=float),
        q,
        np.ascontiguousarray(solution.v, dtype=float),
        np.ascontiguousarray(solution.tau, dtype=float),
        np.ascontiguousarray(forces),
        schedule,
    )
