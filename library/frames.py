r"""Map a manway-frame trajectory into the world, at any manway of a column.

With :math:`T = (R, o)` the transform from the manway frame M to the world W
(``ColumnGeometry.transform_manway_to_world(i)``), each knot's base pose and contact
forces become

.. math::

    p^W = R\, p^M + o, \qquad \mathrm{quat}^W = \mathrm{quat}(R) \otimes \mathrm{quat}^M,
    \qquad f^W = R\, f^M.

Joint positions, torques and ``v`` are unchanged: pinocchio's base twist is expressed in
the base frame, which moves rigidly with the base.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from library.exceptions import ColumnMismatchError, FrameError
from library.metadata import TransitionGeometry
from library.trajectory import MANWAY_FRAME, Trajectory
from models import ColumnGeometry

RIGID_TOLERANCE = 1e-9  # [-] allowed deviation of R^T R from identity and of det R from 1


TURN = np.diag([-1.0, -1.0, 1.0, 1.0])  # the manway frame turned by pi about its z axis


def transform_transition_to_world(
    column: ColumnGeometry, tray_index: int, turned: bool = False
) -> np.ndarray:
    """Homogeneous transform (4, 4) from the frame a transition is written in to the world:
    tray ``tray_index``'s manway frame, turned by pi about z if ``turned`` (the hole is
    symmetric, so the same motion fits it from either long side)."""
    transform = column.transform_manway_to_world(tray_index)
    return transform @ TURN if turned else transform


def trajectory_in_world(
    trajectory: Trajectory,
    column: ColumnGeometry,
    tray_index: int,
    turned: bool = False,
    anchor: np.ndarray | None = None,
) -> Trajectory:
    """The trajectory played through tray ``tray_index``'s manway, base poses in the world.

    Args:
        trajectory: a manway-frame trajectory (as loaded from the library).
        column: the column it is played in.
        tray_index: the tray whose manway the motion passes through (the upper tray of a
            transition: ``i`` for down from tray ``i`` to ``i + 1``, and for up from
            ``i + 1`` to ``i``).
        turned: play it in the manway frame turned by pi about z (the other long side).
        anchor: a rigid world-to-world transform (4, 4) applied after, moving the plan onto
            the stance the robot measures at its start (``":anchored"`` ends the frame).

    Returns:
        A new trajectory with ``frame == "world:tray<i>"`` (which :func:`library.save` refuses).

    Raises:
        ColumnMismatchError: that tray's manway (or the column's spacing or plate
            thickness) differs from the geometry the trajectory was made for; ``load``
            checks only tray 0's manway (``ColumnGeometry.transition_geometry``).
        FrameError: bad tray index, or the trajectory is not in the manway frame.
    """
    if not 0 <= tray_index < column.n_trays:
        raise FrameError(
            f"{trajectory.name}: tray index {tray_index} outside 0..{column.n_trays - 1}"
        )
    manway = column.trays[tray_index].manway
    here = TransitionGeometry(
        tray_spacing=column.tray_spacing,
        plate_thickness=column.plate_thickness,
        manway_length=manway.length,
        manway_width=manway.width,
    )
    differences = trajectory.metadata.geometry.differences(here)
    if differences:
        raise ColumnMismatchError(
            f"{trajectory.name}: cannot play through the manway of tray {tray_index} of "
            f"{column.source}: " + "; ".join(differences)
        )
    transform = transform_transition_to_world(column, tray_index, turned)
    frame = f"world:tray{tray_index}" + (":turned" if turned else "")
    if anchor is not None:
        transform, frame = np.asarray(anchor, dtype=float) @ transform, frame + ":anchored"
    return transform_trajectory(trajectory, transform, frame)


def transform_trajectory(
    trajectory: Trajectory, transform_manway_to_world: np.ndarray, frame: str
) -> Trajectory:
    """Apply a rigid transform (4, 4) from the manway frame to the base poses and forces."""
    if trajectory.frame != MANWAY_FRAME:
        raise FrameError(
            f"{trajectory.name}: already in frame {trajectory.frame!r}, expected {MANWAY_FRAME!r}"
        )
    T = np.asarray(transform_manway_to_world, dtype=float)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise FrameError(
            f"{trajectory.name}: transform must be a finite (4, 4) array, got {T.shape}"
        )
    R, o = T[:3, :3], T[:3, 3]
    if (
        np.abs(R.T @ R - np.eye(3)).max() > RIGID_TOLERANCE
        or abs(np.linalg.det(R) - 1.0) > RIGID_TOLERANCE
        or np.abs(T[3] - [0.0, 0.0, 0.0, 1.0]).max() > 0.0
    ):
        raise FrameError(f"{trajectory.name}: transform is not a rigid motion:\n{T}")
    q = np.array(trajectory.q, dtype=float)
    q[:, :3] = trajectory.q[:, :3] @ R.T + o
    q[:, 3:7] = quaternion_multiply(quaternion_from_rotation(R), trajectory.q[:, 3:7])
    forces = np.einsum("ij,nkj->nki", R, trajectory.contact_forces)
    return dataclasses.replace(trajectory, q=q, contact_forces=forces, frame=frame)


def quaternion_from_rotation(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (4,) xyzw, w >= 0, of a rotation matrix (3, 3) (Shepperd's method)."""
    trace = float(np.trace(R))
    candidates = [trace, R[0, 0], R[1, 1], R[2, 2]]
    best = int(np.argmax(candidates))
    if best == 0:
        w = 0.5 * np.sqrt(1.0 + trace)
        x, y, z = (
            (R[2, 1] - R[1, 2]) / (4 * w),
            (R[0, 2] - R[2, 0]) / (4 * w),
            (R[1, 0] - R[0, 1]) / (4 * w),
        )
    else:
        i = best - 1
        j, k = (i + 1) % 3, (i + 2) % 3
        xyz = np.zeros(3)
        xyz[i] = 0.5 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        xyz[j] = (R[j, i] + R[i, j]) / (4 * xyz[i])
        xyz[k] = (R[k, i] + R[i, k]) / (4 * xyz[i])
        w = (R[k, j] - R[j, k]) / (4 * xyz[i])
        x, y, z = xyz
    quat = np.array([x, y, z, w])
    return quat if w >= 0.0 else -quat


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of xyzw quaternions, broadcasting over leading axes."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )
