"""Sizes of q, v and tau of the current robot, read from its URDF without pinocchio."""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from typing import NamedTuple

from models.robot_description import description_hash, robot_urdf

_FREE_FLYER_NQ, _FREE_FLYER_NV = 7, 6  # position + quaternion; linear + angular velocity
_JOINT_SIZES = {"revolute": (1, 1), "prismatic": (1, 1), "continuous": (2, 1)}  # (nq, nv)


class RobotDimensions(NamedTuple):
    """Array widths a trajectory of the robot must have.

    Attributes:
        nq: configuration size (free-flyer base + joints).
        nv: velocity size.
        n_act: number of actuated joints (effort limit > 0).
    """

    nq: int
    nv: int
    n_act: int


@functools.cache
def current_robot_dimensions() -> tuple[str, RobotDimensions]:
    """The current robot description's hash and dimensions (cached; ~15 ms the first time)."""
    nq, nv, n_act = _FREE_FLYER_NQ, _FREE_FLYER_NV, 0
    for joint in ET.fromstring(robot_urdf()).iter("joint"):
        sizes = _JOINT_SIZES.get(joint.get("type", "fixed"))
        if sizes is None:
            continue
        nq, nv = nq + sizes[0], nv + sizes[1]
        limit = joint.find("limit")
        if limit is not None and float(limit.get("effort", "0")) > 0.0:
            n_act += 1
    return description_hash(), RobotDimensions(nq, nv, n_act)
