"""The column geometry a transition meets, in the frame it is played in.

A verdict must hold for any column that puts the same geometry around the motion and for
no other, so it is bound to this: the transition geometry, the friction, and the lower
tray's hole and the two rims in the (turned) manway frame, each only if it comes within
``RELEVANCE`` of the motion's footprint (every contact point and the base, at every knot).
"""

from __future__ import annotations

import math

import numpy as np

import library
from library.verdicts import MotionGeometry
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.verification.plan_contacts import plan_contacts
from player.verification.support_polygon import signed_distances

RELEVANCE = 0.3  # [m] features farther than this from the footprint do not bind a verdict


def motion_geometry(
    robot: RobotModel,
    column: ColumnGeometry,
    trajectory: library.Trajectory,
    tray_index: int,
    turned: bool,
) -> MotionGeometry:
    """The geometry ``trajectory`` (manway frame) meets at ``tray_index``, heading ``turned``."""
    world = library.trajectory_in_world(trajectory, column, tray_index, turned)
    contacts = plan_contacts(robot, column, world)
    footprint = np.vstack([contacts.positions[:, :, :2].reshape(-1, 2), world.q[:, :2]])
    to_frame = np.linalg.inv(library.transform_transition_to_world(column, tray_index, turned))
    frame_yaw = math.atan2(to_frame[1, 0], to_frame[0, 0])

    def in_frame(xy: np.ndarray) -> np.ndarray:
        return to_frame[:2, :2] @ xy + to_frame[:2, 3]

    lower = tray_index + 1
    hole = column.manway_vertices_in_world(lower)
    near_hole = _distance_to_polygon(footprint, hole) < RELEVANCE
    manway = column.trays[lower].manway
    hole_pose = None
    if near_hole:
        x, y = in_frame(column.manway_center_in_world(lower)[:2])
        yaw = (manway.yaw + frame_yaw + 0.5 * math.pi) % math.pi - 0.5 * math.pi  # mod pi
        hole_pose = (float(x), float(y), float(yaw))

    def rim(index: int) -> tuple[float, float, float] | None:
        center = column.tray_center_in_world(index)[:2]
        gap = column.tray_radius - np.linalg.norm(footprint - center, axis=1).max()
        if gap >= RELEVANCE:
            return None
        x, y = in_frame(center)
        return (float(x), float(y), float(column.tray_radius))

    this = column.trays[tray_index].manway
    return MotionGeometry(
        tray_spacing=column.tray_spacing,
        plate_thickness=column.plate_thickness,
        manway_length=this.length,
        manway_width=this.width,
        friction=column.friction,
        lower_hole=hole_pose,
        upper_rim=rim(tray_index),
        lower_rim=rim(lower),
    )


def _distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> float:
    """[m] smallest distance from ``points`` (N, 2) to a convex ``polygon`` (V, 2) (0 inside)."""
    return max(0.0, -float(signed_distances(points, polygon).max()))
