r"""``StanceRetarget``: a library trajectory's base pose held in the world by the stance legs.

The transition controller tracks a trajectory's joints. Joint tracking alone keeps the
base where the plan has it only while the feet stand where the plan put them; a start
away from the first knot (the walked approach leaves ~1 cm), or feet that roll or slide
(MuJoCo measured up to 4 cm during *up*), carry the whole motion with them, the arm's
boom into the manway's edge included. This module closes that loop through the legs.
When a foot's stance begins (its touch-down, or the start of the motion) its horizontal
offset from the plan is latched in the world,
:math:`\delta = (p_{foot} - p^d_{foot})_{xy}` with the measured foot-sphere centre
:math:`p_{foot} = p + R\,\mathrm{FK}_{leg}(q_{leg})` and the planned one
:math:`p^d_{foot} = p_d + R_d\,\mathrm{FK}_{leg}(q^d_{leg})`; for the rest of the stance the
leg's reference is the posture that holds the **planned base pose** over the planned foot
moved by :math:`\delta` and by how far its ball has rolled since (``rolling``):

.. math::

    q^{ref}_{leg} = q^d_{leg} + w\,\big(\mathrm{IK}_{leg}(\mathrm{FK}_{leg}(q^d_{leg})
    + R_d^\top (\delta + \rho)) - q^d_{leg}\big), \qquad
    \rho = r\,(\theta_y, -\theta_x, 0),

with :math:`p_d, R_d` the planned base position and orientation (world), the closed-form
leg kinematics of :class:`~player.control.leg_kinematics.LegKinematics`, and
:math:`\theta` the rotation vector of the planned calf's turn in the world since the
stance began: a ball of radius :math:`r` rolling without slip moves its centre by
:math:`\omega \times r e_z`. The library's plans hold each ball's centre still while its
calf turns (a ball can do that only by sliding); in MuJoCo, as on a plate, it rolls, and
*up*'s feet rolled 3-4 cm. (Planning the rolling instead, in the NLP, stalled IPOPT's
fine stage: docs/trajopt-tuning.md.) The offset is
latched, not measured afresh each tick: a reference that followed the measured foot would
follow a foot the legs push, and walk away with it (tried: the feet of *down* drifted 4 cm
in 3 s). A swing leg keeps the plan's joints but for its foot's height: one damped
least-squares step keeps the foot at its planned world height from the measured base, so
a base that sags or pitches does not carry it into the plate early. While the wheel is on
its plate the arm's yaw keeps it where it stood across the arm (it cannot slide along its
axle). At each touch-down or lift-off (and the start) a leg blends from the correction it
had to its new one over ``blend`` seconds, weight :math:`w` from 0 to 1, and no correction
changes faster than ``rate_max``, so the reference never jumps. Where the plan and the
measured robot agree the corrections are zero but for the rolling.

Points are Python floats (three numbers per point), as in the leg kinematics; the calf's
turn is a 3x3 numpy product and pinocchio's ``log3``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import robot_description as rd
from models.robot_description import FOOT_RADIUS
from models.robot_model import RobotModel
from models.rotations import rotation_from_xyzw
from player.control.exceptions import ControlError, UnreachableFootError
from player.control.leg_kinematics import LegKinematics


@dataclass(frozen=True, slots=True)
class RetargetConfig:
    """How the legs (and the arm's yaw) take the measured offsets out.

    Attributes:
        blend: [s] time a correction takes to fade in after a touch-down or the start,
            and to fade out after a lift-off.
        max_correction: [m] largest distance between a stance foot's measured position and
            where the leg's planned joints put it under the planned base; beyond it the
            plan no longer describes the robot (a fall, a foot lost) and retargeting stops
            with a :class:`ControlError`.
        rolling: follow the foot ball as it rolls on the plate while the plan turns its calf
            (the library's plans hold each ball's centre still, which a ball on a plate
            cannot do without sliding; the rolling carried *up*'s base 3-4 cm).
        swing: keep each swing foot at its planned height in the world from the
            measured base (else a swing leg plays the plan's joints, and a base that sags
            or pitches takes the foot with it: *up*'s rear feet touched the upper plate
            0.12 s early, 3 cm low). Height only: correcting the horizontal place too
            made a tucked front leg's hip demand 1.4 times its torque limit for 0.1 s
            after a start 2 deg off. The step is a damped least-squares one from the
            plan's joints, so a leg near its singularity takes what it can.
        swing_damping: [m] the damped least squares' lambda.
        swing_step_max: [rad] largest joint change of a swing leg's correction.
        rate_max: [rad/s] fastest change of any leg's correction: a front leg tucked near
            its singularity swung its hip's correction so fast that the PD demanded twice
            the hip's torque limit for 0.2 s (damping alone did not prevent it; capping
            the correction at 0.1 rad instead let *up*'s rear feet land 50 ms early).
        wheel: while the wheel is on its plate, turn the arm's yaw to keep it where it
            stood (a start turned by 2 deg put it 2 cm aside, and the base brought back
            to the plan dragged it along its axle: torques over the limits for 0.09 s).
        wheel_swing: while the wheel is off its plate, turn the arm's pitch to keep it at
            its planned height in the world from the measured base (as ``swing`` does for
            a foot): *down* started 2 cm behind its first knot pitched the base 3 deg
            during the reach and put the wheel on the lower plate 1.5 cm low, 80 ms early.
    """

    blend: float = 0.3
    max_correction: float = 0.08
    rolling: bool = True
    swing: bool = True
    swing_damping: float = 0.02
    swing_step_max: float = 0.3
    rate_max: float = 2.0
    wheel: bool = True
    wheel_swing: bool = True

    def __post_init__(self) -> None:
        if not self.blend > 0.0:
            raise ValueError(f"blend must be > 0 s, not {self.blend}")
        if not self.max_correction > 0.0:
            raise ValueError(f"max_correction must be > 0 m, not {self.max_correction}")


def _rotation(quaternion: np.ndarray) -> list[float]:
    """Row-major 3x3 rotation of a pinocchio quaternion (x, y, z, w), as Python floats."""
    return rotation_from_xyzw(quaternion).ravel().tolist()


class StanceRetarget:
    """Rewrites the legs and the arm's yaw of a trajectory's reference each tick (module
    docstring).

    Args:
        robot: the robot model (leg geometry, joint indices).
        config: blend time and the largest correction.

    Attributes:
        weights: (4,) [-] how far each leg has blended from the correction it had at its
            last touch-down or lift-off to its current one (``LEG_NAMES`` order).
        offsets: (4,) [m] horizontal distance of each foot from its planned place when its
            current (or last) stance began.
    """

    def __init__(self, robot: RobotModel, config: RetargetConfig = RetargetConfig()) -> None:
        self.config = config
        self.legs = tuple(LegKinematics.from_robot_model(robot, leg) for leg in rd.LEG_NAMES)
        self.q_index = tuple(robot.joint_q_index(f"{leg}_hip_joint") for leg in rd.LEG_NAMES)
        for i, leg in zip(self.q_index, rd.LEG_NAMES, strict=True):
            rest = (
                robot.joint_q_index(f"{leg}_thigh_joint"),
                robot.joint_q_index(f"{leg}_calf_joint"),
            )
            if rest != (i + 1, i + 2):
                raise ValueError(f"leg {leg}: its joints are not consecutive in q")
        self.weights = np.zeros(len(self.legs))
        self.offsets = np.zeros(len(self.legs))
        model = robot.model
        self._model, self._data = model, model.createData()
        self._yaw_joint = model.getJointId("arm_yaw_joint")
        self._yaw_q = robot.joint_q_index("arm_yaw_joint")
        self._pitch_q = robot.joint_q_index("arm_pitch_joint")
        self._pitch_v = model.joints[model.getJointId("arm_pitch_joint")].idx_v
        self._mixed = np.zeros(model.nq)  # the measured base with the planned joints
        self._wheel_frame = robot.frame_id(rd.WHEEL_CONTACT_FRAME)
        self.reset()

    def reset(self, q: np.ndarray | None = None, q_first: np.ndarray | None = None) -> None:
        """Start of a motion: no foothold latched; no correction applied, or, given the
        measured ``q`` and the first knot ``q_first`` (nq,), the one that makes each leg's
        first reference its measured posture, so that the reference does not jump at a
        start from a live robot (a walker's stance a few cm off the knot): the blend to the
        retargeted posture then starts there."""
        n = len(self.legs)
        self.weights[:] = 0.0
        self.offsets[:] = 0.0
        self._mode: list[str] = ["" for _ in range(n)]
        self._applied = [(0.0, 0.0, 0.0) for _ in range(n)]
        if q is not None and q_first is not None:
            for leg_i, i in enumerate(self.q_index):
                self._applied[leg_i] = (
                    float(q[i] - q_first[i]),
                    float(q[i + 1] - q_first[i + 1]),
                    float(q[i + 2] - q_first[i + 2]),
                )
        self._frozen = [(0.0, 0.0, 0.0) for _ in range(n)]
        self._offsets_xy = [(0.0, 0.0) for _ in range(n)]
        self._touchdown_turn = [np.eye(3) for _ in range(n)]
        self._wheel_mode = ""
        self._wheel_offset = np.zeros(3)
        self._wheel_weight = 0.0
        self._wheel_frozen = self._wheel_applied = 0.0
        self._pitch_mode = ""
        self._pitch_weight = self._pitch_frozen = self._pitch_applied = 0.0

    def apply(self, q: np.ndarray, q_desired: np.ndarray, stance: np.ndarray, dt: float) -> None:
        """Rewrite the leg joints of ``q_desired`` (nq,) in place for measured ``q`` (nq,).

        Args:
            q: measured configuration, world frame (pinocchio conventions).
            q_desired: the trajectory's configuration at this tick, world frame.
            stance: (5,) bool, the plan's contacts in ``library.CONTACT_NAMES`` order (the
                feet in ``LEG_NAMES`` order, then the wheel).
            dt: [s] tick period.

        Raises:
            ControlError: a foot starts its stance more than ``max_correction`` from its
                planned place, or no leg posture reaches a target.
        """
        step = dt / self.config.blend
        base_d = (float(q_desired[0]), float(q_desired[1]), float(q_desired[2]))
        rd_ = _rotation(q_desired[3:7])
        base_m = (float(q[0]), float(q[1]), float(q[2]))
        rm = _rotation(q[3:7])
        for leg_i, leg in enumerate(self.legs):
            i = self.q_index[leg_i]
            planned = (float(q_desired[i]), float(q_desired[i + 1]), float(q_desired[i + 2]))
            mode = "stance" if stance[leg_i] else ("swing" if self.config.swing else "plan")
            ax, ay, az = leg.forward(*planned)
            if mode != self._mode[leg_i]:  # blend from the correction applied until now
                self._mode[leg_i] = mode
                self._frozen[leg_i] = self._applied[leg_i]
                self.weights[leg_i] = 0.0
                if mode == "stance":
                    self._latch(leg_i, q, rm, base_d, rd_, (ax, ay, az))
                    self._touchdown_turn[leg_i] = _calf_in_world(rd_, planned)
                else:
                    self.offsets[leg_i] = 0.0
            w = self.weights[leg_i] = min(1.0, self.weights[leg_i] + step)
            if mode == "stance":
                ox, oy = self._offsets_xy[leg_i]
                if self.config.rolling:
                    rx, ry = self._rolled(leg_i, rd_, planned)
                    ox, oy = ox + rx, oy + ry
                # the planned foot moved by the latched offset and its roll, world frame,
                # seen from the planned base
                tx = ax + rd_[0] * ox + rd_[3] * oy
                ty = ay + rd_[1] * ox + rd_[4] * oy
                tz = az + rd_[2] * ox + rd_[5] * oy
            elif mode == "swing":
                # how far below its planned height (world z) the foot is carried by the
                # measured base, as a move in the measured base's frame
                low = base_d[2] + rd_[6] * ax + rd_[7] * ay + rd_[8] * az
                low -= base_m[2] + rm[6] * ax + rm[7] * ay + rm[8] * az
                tx, ty, tz = ax + rm[6] * low, ay + rm[7] * low, az + rm[8] * low
            if mode == "plan":
                live = (0.0, 0.0, 0.0)
            elif mode == "swing":  # small, and a tucked leg is near its singularity
                live = self._damped_step(leg, planned, (tx - ax, ty - ay, tz - az))
            else:
                try:
                    target = leg.inverse(tx, ty, tz)
                except UnreachableFootError as error:
                    raise ControlError(f"retargeting stance leg {leg.name}: {error}") from error
                live = (target[0] - planned[0], target[1] - planned[1], target[2] - planned[2])
            f, before = self._frozen[leg_i], self._applied[leg_i]
            most = self.config.rate_max * dt
            applied = (
                before[0] + min(max(f[0] + w * (live[0] - f[0]) - before[0], -most), most),
                before[1] + min(max(f[1] + w * (live[1] - f[1]) - before[1], -most), most),
                before[2] + min(max(f[2] + w * (live[2] - f[2]) - before[2], -most), most),
            )
            self._applied[leg_i] = applied
            q_desired[i] = planned[0] + applied[0]
            q_desired[i + 1] = planned[1] + applied[1]
            q_desired[i + 2] = planned[2] + applied[2]
        wheel_down = bool(stance[len(self.legs)])
        if self.config.wheel_swing:  # before the yaw's correction: it reads the plan's arm
            self._wheel_height(q, q_desired, not wheel_down, step, dt)
        if self.config.wheel:
            self._wheel(q, q_desired, wheel_down, step)

    def _wheel_height(
        self, q: np.ndarray, q_desired: np.ndarray, free: bool, step: float, dt: float
    ) -> None:
        """Turn the arm's pitch so the wheel, while the plan has it off its plate, is at its
        planned height in the world from the measured base: one damped least-squares step
        on the pitch, ``j dz / (j^2 + lambda^2)``, with ``j`` the wheel's dz/dpitch."""
        mode = "free" if free else "contact"
        if mode != self._pitch_mode:
            self._pitch_mode = mode
            self._pitch_frozen = self._pitch_applied
            self._pitch_weight = 0.0
        w = self._pitch_weight = min(1.0, self._pitch_weight + step)
        live = 0.0
        if free:
            model, data, frame = self._model, self._data, self._wheel_frame
            pin.framesForwardKinematics(model, data, q_desired)
            planned = float(data.oMf[frame].translation[2])
            mixed = self._mixed
            np.copyto(mixed, q_desired)
            mixed[:7] = q[:7]
            jacobian = pin.computeFrameJacobian(
                model, data, mixed, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            pin.updateFramePlacement(model, data, frame)
            low = planned - float(data.oMf[frame].translation[2])
            j = float(jacobian[2, self._pitch_v])
            live = j * low / (j * j + self.config.swing_damping**2)
            most = self.config.swing_step_max
            live = min(max(live, -most), most)
        target = self._pitch_frozen + w * (live - self._pitch_frozen)
        most = self.config.rate_max * dt
        self._pitch_applied += min(max(target - self._pitch_applied, -most), most)
        q_desired[self._pitch_q] += self._pitch_applied

    def _wheel(self, q: np.ndarray, q_desired: np.ndarray, rolling: bool, step: float) -> None:
        """Turn the arm's yaw so the wheel, while the plan has it on its plate, stays where
        it stood when its contact began (its latched world offset from the plan), against
        the base the stance legs bring back to the plan: the wheel cannot slide along its
        axle. Only the offset across the arm is taken out (about the yaw axis); along it
        the wheel rolls."""
        mode = "contact" if rolling else "free"
        model, data = self._model, self._data
        if mode != self._wheel_mode:
            self._wheel_mode = mode
            self._wheel_frozen = self._wheel_applied
            self._wheel_weight = 0.0
            if mode == "contact":
                pin.framesForwardKinematics(model, data, q)
                measured = data.oMf[self._wheel_frame].translation.copy()
                pin.framesForwardKinematics(model, data, q_desired)
                self._wheel_offset = measured - data.oMf[self._wheel_frame].translation
                self._wheel_offset[2] = 0.0
        w = self._wheel_weight = min(1.0, self._wheel_weight + step)
        live = 0.0
        if mode == "contact":
            pin.forwardKinematics(model, data, q_desired)
            joint = data.oMi[self._yaw_joint]
            wheel = pin.updateFramePlacement(model, data, self._wheel_frame).translation
            ux, uy, uz = joint.rotation[:, 2].tolist()  # the yaw axis
            origin = joint.translation.tolist()
            ax, ay, az = (float(wheel[k]) - origin[k] for k in range(3))
            along = ax * ux + ay * uy + az * uz
            ax, ay, az = ax - along * ux, ay - along * uy, az - along * uz  # across the axis
            ox, oy, oz = self._wheel_offset.tolist()
            turned = ux * (ay * oz - az * oy) + uy * (az * ox - ax * oz) + uz * (ax * oy - ay * ox)
            live = turned / (ax * ax + ay * ay + az * az)
        self._wheel_applied = self._wheel_frozen + w * (live - self._wheel_frozen)
        q_desired[self._yaw_q] += self._wheel_applied

    def _damped_step(
        self,
        leg: LegKinematics,
        angles: tuple[float, float, float],
        move: tuple[float, float, float],
    ) -> tuple[float, float, float]:
        """[rad] joint step moving the foot by ``move`` [m] (base frame) from ``angles``:
        damped least squares ``J^T (J J^T + lambda^2 I)^-1 move``, ``lambda`` =
        ``RetargetConfig.swing_damping``."""
        jacobian = np.array(leg.jacobian(leg.points(*angles))).T  # (3, 3) columns dp/dq
        damping = self.config.swing_damping**2 * np.eye(3)
        step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping, np.array(move))
        largest = float(np.max(np.abs(step)))
        if largest > self.config.swing_step_max:  # a tucked leg: take what it can
            step *= self.config.swing_step_max / largest
        return float(step[0]), float(step[1]), float(step[2])

    def _rolled(
        self, leg_i: int, rd_: Sequence[float], planned: tuple[float, float, float]
    ) -> tuple[float, float]:
        """[m] (x, y) in the world that leg ``leg_i``'s ball has rolled since its stance
        began, as the plan turns its calf: ``r (theta_y, -theta_x)``, ``theta`` the rotation
        vector of the turn (the ball rolls without slip, ``v = omega x r e_z``)."""
        turn = _calf_in_world(rd_, planned) @ self._touchdown_turn[leg_i].T
        theta = pin.log3(turn)
        return FOOT_RADIUS * float(theta[1]), -FOOT_RADIUS * float(theta[0])

    def _latch(
        self,
        leg_i: int,
        q: np.ndarray,
        r: Sequence[float],
        base_d: tuple[float, float, float],
        rd_: Sequence[float],
        planned_foot: tuple[float, float, float],
    ) -> None:
        """Record where leg ``leg_i``'s foot starts its stance, horizontally, against the
        plan (world frame); its height stays the plan's (the plate's)."""
        leg, i = self.legs[leg_i], self.q_index[leg_i]
        fx, fy, fz = leg.forward(float(q[i]), float(q[i + 1]), float(q[i + 2]))
        ax, ay, az = planned_foot
        ox = float(q[0]) + r[0] * fx + r[1] * fy + r[2] * fz
        ox -= base_d[0] + rd_[0] * ax + rd_[1] * ay + rd_[2] * az
        oy = float(q[1]) + r[3] * fx + r[4] * fy + r[5] * fz
        oy -= base_d[1] + rd_[3] * ax + rd_[4] * ay + rd_[5] * az
        offset = math.hypot(ox, oy)
        if offset > self.config.max_correction:
            raise ControlError(
                f"stance foot {leg.name} starts {offset:.3f} m from its planned place "
                f"(more than {self.config.max_correction} m)"
            )
        self._offsets_xy[leg_i] = (ox, oy)
        self.offsets[leg_i] = offset


def _calf_in_world(base: Sequence[float], angles: tuple[float, float, float]) -> np.ndarray:
    """(3, 3) orientation of a calf (and its foot ball) in the world, for the base's
    row-major rotation ``base`` and the leg's (hip about x, thigh and knee about y) angles."""
    q1, q23 = angles[0], angles[1] + angles[2]
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q23), math.sin(q23)
    in_base = np.array(
        [[c2, 0.0, s2], [s1 * s2, c1, -s1 * c2], [-c1 * s2, s1, c1 * c2]]
    )  # R_x(q1) R_y(q2 + q3)
    return np.asarray(base).reshape(3, 3) @ in_base
