r"""Re-anchoring a library plan onto the stance the robot measures at its start.

A walked approach leaves the robot a little off a transition's first knot. Let the
first knot's base stand at :math:`p_0` (world, x-y) with heading :math:`\psi_0`, and the
measured base at :math:`p` with heading :math:`\psi`. In the frame of the planned heading
the start offset is

.. math::

    (f, l) = R(-\psi_0)\,(p - p_0), \qquad \gamma = \mathrm{wrap}(\psi - \psi_0),

forward, left and yaw. Re-anchoring moves the whole plan rigidly in the plate's plane by
the part of that offset the plan has room for, :math:`(f_a, l_a, \gamma_a)` = the offset
clipped into :class:`AnchorLimits`: it turns the plan by :math:`\gamma_a` about
:math:`p_0`, then shifts it by :math:`R(\psi_0)\,(f_a, l_a)`:

.. math::

    T = \mathrm{Trans}\big(p_0 + R(\psi_0)(f_a, l_a)\big)\,R_z(\gamma_a)\,\mathrm{Trans}(-p_0).

Whatever is left (the offset beyond the limits) the stance retargeting takes out during
the motion, by holding the planned base pose over the feet where they stand. The default
limits move the plan forward and sideways only, never backward nor turned: measured on the
committed *down* and *up* from 2 cm / 5 deg off, a plan moved 2 cm back put the rear feet
on the upper plate's edge as they came through the hole, and a plan turned 5 deg about the
base swung its rear feet 3 cm, onto that edge (*down*) and onto the hole's end (*up*).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.rotations import yaw_from_xyzw


@dataclass(frozen=True, slots=True)
class AnchorLimits:
    """The start offset a plan may be moved by (each an interval [low, high]).

    Attributes:
        forward: [m] along the planned heading at the first knot (toward the hole for
            the library's transitions).
        left: [m] across it.
        yaw: [rad] about the vertical.
    """

    forward: tuple[float, float] = (0.0, 0.02)
    left: tuple[float, float] = (-0.02, 0.02)
    yaw: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("forward", "left", "yaw"):
            low, high = getattr(self, name)
            if not low <= 0.0 <= high:
                raise ValueError(f"AnchorLimits.{name} must contain 0, not {(low, high)}")


def start_offset(q: np.ndarray, first: np.ndarray) -> tuple[float, float, float]:
    """(forward [m], left [m], yaw [rad]) of the base of ``q`` (nq,) from the base of
    ``first`` (nq,), both world frame, in the frame of ``first``'s heading; yaw wrapped
    into [-pi, pi)."""
    heading = yaw_from_xyzw(first[3:7])
    c, s = math.cos(heading), math.sin(heading)
    dx, dy = float(q[0] - first[0]), float(q[1] - first[1])
    turn = yaw_from_xyzw(q[3:7]) - heading
    turn = (turn + math.pi) % (2.0 * math.pi) - math.pi
    return c * dx + s * dy, -s * dx + c * dy, turn


def anchor_transform(q: np.ndarray, first: np.ndarray, limits: AnchorLimits) -> np.ndarray:
    """The world-to-world rigid transform (4, 4) that moves a plan whose first knot is
    ``first`` (nq,) onto the measured ``q`` (nq,), by at most ``limits``."""
    forward, left, yaw = start_offset(q, first)
    forward = min(max(forward, limits.forward[0]), limits.forward[1])
    left = min(max(left, limits.left[0]), limits.left[1])
    yaw = min(max(yaw, limits.yaw[0]), limits.yaw[1])
    heading = yaw_from_xyzw(first[3:7])
    c, s = math.cos(heading), math.sin(heading)
    cy, sy = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = ((cy, -sy), (sy, cy))
    pivot = np.array([first[0], first[1]], dtype=float)
    shift = np.array([c * forward - s * left, s * forward + c * left])
    T[:2, 3] = pivot + shift - T[:2, :2] @ pivot
    return T
