r"""``LegKinematics``: closed-form kinematics of one A1 leg (hip abduction, hip pitch, knee).

In the base frame (every joint placement of the leg has the base's orientation), with the
hip abduction joint at :math:`h` turning about x by :math:`q_1`, the thigh joint offset
:math:`t`, the knee offset :math:`c` and the foot-sphere centre :math:`f` (all read from the
pinocchio model), the thigh and knee turning about y by :math:`q_2, q_3`:

.. math::

    p(q) = h + R_x(q_1) \left(t + R_y(q_2) \left(c + R_y(q_3) f\right)\right).

Inverse, for a target :math:`p`, with :math:`u = p - h` and
:math:`d = t_y + c_y + f_y` (the lateral offset, invariant under :math:`R_y`):

1. hip: :math:`(R_x(q_1)^\top u)_y = d` with the foot below the hip,
   :math:`q_1 = \operatorname{atan2}(u_z, u_y) + \arccos(d / \|u_{yz}\|)`;
2. knee: with :math:`w = (R_x(q_1)^\top u - t)_{xz}`,
   :math:`c \cdot R_y(q_3) f = \rho \cos(q_3 - \phi) = (\|w\|^2 - \|c\|^2 - \|f\|^2) / 2`,
   :math:`\rho = \|c_{xz}\| \|f_{xz}\|`, :math:`\phi = \operatorname{atan2}(c_x f_z - c_z f_x,
   c_x f_x + c_z f_z)`, on the side of :math:`\phi` that holds the knee's joint range;
3. thigh: :math:`R_y` adds to the angle :math:`\operatorname{atan2}(x, z)` of an x-z vector,
   so :math:`q_2 = \operatorname{atan2}(w_x, w_z) - \operatorname{atan2}(e_x, e_z)` with
   :math:`e = c + R_y(q_3) f`.

Each angle is wrapped into the :math:`2\pi` window centred on its joint range, then clipped
to that range, hip first: the knee and thigh are solved for the clipped hip angle and the
thigh for the clipped knee angle, so a saturated leg still points its foot at the target.
A target that no angles reach (inside the hip's lateral offset, or nearer or farther from
the thigh joint than the knee allows) raises :class:`UnreachableFootError`.

Rates, in the base frame with :math:`a = R_x(q_1) e_y` the thigh and knee axis and
:math:`P_2, P_3, p` the thigh joint, knee and foot: the Jacobian is
:math:`J = [e_x \times (p - h),\ a \times (p - P_2),\ a \times (p - P_3)]`, and the foot's
acceleration at zero joint acceleration (:math:`\dot J \dot q`) follows from the usual
propagation along the chain, :math:`\omega_1 = \dot q_1 e_x`,
:math:`\omega_2 = \omega_1 + \dot q_2 a`, :math:`\omega_3 = \omega_2 + \dot q_3 a`,
:math:`\alpha_2 = \omega_1 \times \dot q_2 a`, :math:`\alpha_3 = \omega_1 \times (\dot q_2
+ \dot q_3) a`, and for a point B fixed on the body of A,
:math:`\ddot B = \ddot A + \alpha \times (B - A) + \omega \times (\omega \times (B - A))`.

All arithmetic is on Python floats (three numbers per point): for a 3-DOF leg that is
several times faster than numpy, whose per-call overhead dominates at this size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.robot_model import RobotModel
from player.control.exceptions import UnreachableFootError

_REACH_TOLERANCE = 1e-9  # [m] targets this far past the workspace boundary are clamped onto it
_TWO_PI = 2.0 * math.pi
_FLOATING_BASE = 1  # pinocchio index of the root joint (0 is the universe)

Vector = tuple[float, float, float]
Angles = tuple[float, float, float]
LegPoints = tuple[float, float, Vector, Vector, Vector]
"""(sin q1, cos q1, thigh joint P2, knee P3, foot p), base frame [-, -, m, m, m]."""


@dataclass(frozen=True, slots=True)
class LegKinematics:
    """Geometry of one leg in the base frame, read from the robot model.

    Attributes:
        name: leg name (``FL``, ``FR``, ``RL``, ``RR``).
        hip: [m] hip abduction joint in the base frame.
        thigh: [m] thigh joint in the hip's frame.
        calf: [m] knee joint in the thigh's frame.
        foot: [m] foot-sphere centre in the calf's frame.
        lower: [rad] lower limit of each joint (hip, thigh, knee).
        upper: [rad] upper limit of each joint.
        centre: [rad] middle of each joint's range; angles are wrapped into
            [centre - pi, centre + pi).
        knee_side: +1 or -1, the side of the knee's bend (the one holding its range).
        reach: [m] (shortest, longest) distance from the thigh joint to the foot centre in
            the leg's x-z plane.
    """

    name: str
    hip: Vector
    thigh: Vector
    calf: Vector
    foot: Vector
    lower: Angles
    upper: Angles
    centre: Angles
    knee_side: float
    reach: tuple[float, float]

    @classmethod
    def from_robot_model(cls, robot: RobotModel, leg: str) -> LegKinematics:
        """Read the leg ``leg`` (e.g. ``"FL"``) from the pinocchio model.

        Raises:
            ValueError: the leg is not a hip (x) - thigh (y) - knee (y) chain on the base
                with unrotated joint placements, which the closed form assumes.
        """
        model = robot.model
        names = (f"{leg}_hip_joint", f"{leg}_thigh_joint", f"{leg}_calf_joint")
        ids = [model.getJointId(name) for name in names]
        foot = model.frames[robot.frame_id(f"{leg}_foot")]
        kinds = ("JointModelRX", "JointModelRY", "JointModelRY")
        parents = (_FLOATING_BASE, ids[0], ids[1])
        for name, joint_id, kind, parent in zip(names, ids, kinds, parents, strict=True):
            if model.joints[joint_id].shortname() != kind or model.parents[joint_id] != parent:
                raise ValueError(f"{name}: the closed-form leg IK needs a {kind} joint here")
        placements = [model.jointPlacements[i] for i in ids] + [foot.placement]
        if foot.parentJoint != ids[2] or not all(
            np.allclose(p.rotation, np.eye(3)) for p in placements
        ):
            raise ValueError(f"{leg}: the closed-form leg IK needs unrotated joint placements")
        hip, thigh, calf, toe = (tuple(float(x) for x in p.translation) for p in placements)
        q_index = [model.joints[i].idx_q for i in ids]
        lower, upper = model.lowerPositionLimit[q_index], model.upperPositionLimit[q_index]
        centre = tuple(float(x) for x in 0.5 * (lower + upper))
        limits = (tuple(float(x) for x in lower), tuple(float(x) for x in upper))
        phi = math.atan2(calf[0] * toe[2] - calf[2] * toe[0], calf[0] * toe[0] + calf[2] * toe[2])
        knee_side = 1.0 if _wrap(centre[2] - phi, 0.0) >= 0.0 else -1.0
        calf_length, foot_length = math.hypot(calf[0], calf[2]), math.hypot(toe[0], toe[2])
        reach = (abs(calf_length - foot_length), calf_length + foot_length)
        return cls(leg, hip, thigh, calf, toe, *limits, centre, knee_side, reach)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ positions
    def inverse(self, x: float, y: float, z: float) -> Angles:
        """Joint angles (q1, q2, q3) [rad] that put the foot centre at (x, y, z) [m], base frame.

        The angles are within the joint limits (see the module docstring for a target that
        needs more).

        Raises:
            UnreachableFootError: no angles reach the target.
        """
        hx, hy, hz = self.hip
        tx, ty, tz = self.thigh
        cx, cy, cz = self.calf
        fx, fy, fz = self.foot
        ux, uy, uz = x - hx, y - hy, z - hz
        lateral = ty + cy + fy
        radius = math.hypot(uy, uz)
        if radius < abs(lateral) - _REACH_TOLERANCE or radius == 0.0:
            raise UnreachableFootError(
                f"leg {self.name}: foot target ({x:.4f}, {y:.4f}, {z:.4f}) m in the base frame "
                f"is {radius:.4f} m from the hip axis, inside its {abs(lateral):.4f} m offset",
                self.name,
                (x, y, z),
            )
        (lo1, lo2, lo3), (hi1, hi2, hi3), centre = self.lower, self.upper, self.centre
        q1 = math.atan2(uz, uy) + math.acos(max(-1.0, min(1.0, lateral / radius)))
        q1 = min(max(_wrap(q1, centre[0]), lo1), hi1)
        s1, c1 = math.sin(q1), math.cos(q1)
        wx, wz = ux - tx, -s1 * uy + c1 * uz - tz
        calf_2, foot_2 = cx * cx + cz * cz, fx * fx + fz * fz
        a, b = cx * fx + cz * fz, cx * fz - cz * fx
        distance = math.hypot(wx, wz)
        shortest, longest = self.reach
        if not shortest - _REACH_TOLERANCE <= distance <= longest + _REACH_TOLERANCE:
            raise UnreachableFootError(
                f"leg {self.name}: foot target ({x:.4f}, {y:.4f}, {z:.4f}) m in the base frame "
                f"is {distance:.4f} m from the thigh joint, outside the knee's "
                f"[{shortest:.4f}, {longest:.4f}] m",
                self.name,
                (x, y, z),
            )
        cosine = (distance * distance - calf_2 - foot_2) / (2.0 * math.sqrt(calf_2 * foot_2))
        q3 = math.atan2(b, a) + self.knee_side * math.acos(max(-1.0, min(1.0, cosine)))
        q3 = min(max(_wrap(q3, centre[2]), lo3), hi3)
        s3, c3 = math.sin(q3), math.cos(q3)
        ex, ez = cx + fx * c3 + fz * s3, cz - fx * s3 + fz * c3
        q2 = math.atan2(wx, wz) - math.atan2(ex, ez)
        return q1, min(max(_wrap(q2, centre[1]), lo2), hi2), q3

    def points(self, q1: float, q2: float, q3: float) -> LegPoints:
        """(sin q1, cos q1, thigh joint, knee, foot centre), points [m] in the base frame."""
        hx, hy, hz = self.hip
        tx, ty, tz = self.thigh
        cx, cy, cz = self.calf
        fx, fy, fz = self.foot
        s1, c1 = math.sin(q1), math.cos(q1)
        s2, c2 = math.sin(q2), math.cos(q2)
        s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
        # In the hip's rotated frame: thigh joint t, knee t + Ry(q2) c, foot + Ry(q2 + q3) f.
        kx, ky, kz = tx + c2 * cx + s2 * cz, ty + cy, tz - s2 * cx + c2 * cz
        px, py, pz = kx + c23 * fx + s23 * fz, ky + fy, kz - s23 * fx + c23 * fz
        return (
            s1,
            c1,
            (hx + tx, hy + c1 * ty - s1 * tz, hz + s1 * ty + c1 * tz),
            (hx + kx, hy + c1 * ky - s1 * kz, hz + s1 * ky + c1 * kz),
            (hx + px, hy + c1 * py - s1 * pz, hz + s1 * py + c1 * pz),
        )

    def forward(self, q1: float, q2: float, q3: float) -> Vector:
        """Foot-sphere centre [m] in the base frame."""
        return self.points(q1, q2, q3)[4]

    # ------------------------------------------------------------------ rates
    def jacobian(self, points: LegPoints) -> tuple[Vector, Vector, Vector]:
        """Columns dp/dq1, dp/dq2, dp/dq3 [m/rad], base frame, at ``points(q)``."""
        s1, c1, thigh, knee, foot = points
        hy, hz = self.hip[1], self.hip[2]
        px, py, pz = foot
        # e_x x (p - h); a x (p - P) with a = (0, c1, s1).
        dx, dy, dz = px - thigh[0], py - thigh[1], pz - thigh[2]
        ex, ey, ez = px - knee[0], py - knee[1], pz - knee[2]
        return (
            (0.0, hz - pz, py - hy),
            (c1 * dz - s1 * dy, s1 * dx, -c1 * dx),
            (c1 * ez - s1 * ey, s1 * ex, -c1 * ex),
        )

    def bias_acceleration(self, points: LegPoints, rates: Angles) -> Vector:
        """Foot acceleration [m/s^2] at zero joint acceleration (Jdot qdot), base frame."""
        s1, c1, thigh, knee, foot = points
        w1, w2, w3 = rates
        # Thigh joint: on the hip body, omega_1 = (w1, 0, 0).
        ry, rz = thigh[1] - self.hip[1], thigh[2] - self.hip[2]
        w1_2 = w1 * w1
        acc_x, acc_y, acc_z = 0.0, -w1_2 * ry, -w1_2 * rz
        # Knee: on the thigh, omega_2 = omega_1 + w2 a, alpha_2 = w1 w2 (0, -s1, c1).
        acc_x, acc_y, acc_z = _rigid_point(
            acc_x, acc_y, acc_z, w1, w2 * c1, w2 * s1, w1 * w2, s1, c1, knee, thigh
        )
        # Foot: on the calf, omega_3 = omega_2 + w3 a, alpha_3 = w1 (w2 + w3) (0, -s1, c1).
        w23 = w2 + w3
        return _rigid_point(
            acc_x, acc_y, acc_z, w1, w23 * c1, w23 * s1, w1 * w23, s1, c1, foot, knee
        )


def _rigid_point(
    acc_x: float,
    acc_y: float,
    acc_z: float,
    omega_x: float,
    omega_y: float,
    omega_z: float,
    alpha: float,
    s1: float,
    c1: float,
    point: Vector,
    origin: Vector,
) -> Vector:
    """Acceleration of ``point`` fixed on a body with the origin's acceleration ``acc``.

    The body turns at omega and its angular acceleration is ``alpha`` (0, -s1, c1).
    """
    rx, ry, rz = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
    # omega x r, then omega x (omega x r) and alpha x r.
    vx = omega_y * rz - omega_z * ry
    vy = omega_z * rx - omega_x * rz
    vz = omega_x * ry - omega_y * rx
    return (
        acc_x + alpha * (-s1 * rz - c1 * ry) + omega_y * vz - omega_z * vy,
        acc_y + alpha * c1 * rx + omega_z * vx - omega_x * vz,
        acc_z + alpha * s1 * rx + omega_x * vy - omega_y * vx,
    )


def _wrap(angle: float, centre: float) -> float:
    """``angle`` [rad] plus a multiple of 2 pi, in [centre - pi, centre + pi)."""
    return angle - _TWO_PI * math.floor((angle - centre + math.pi) / _TWO_PI)
