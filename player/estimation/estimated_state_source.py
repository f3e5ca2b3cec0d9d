r"""``EstimatedStateSource``: the robot state from what a real A1 measures, no ground truth.

Per measurement (the :class:`~player.backends.StateSource` seam, so nothing downstream knows
which source runs):

1. **Legs**: each foot in the base frame and its velocity relative to the base from the
   encoders, by the closed-form leg kinematics the controllers use
   (:class:`~player.control.leg_kinematics.LegKinematics`).
2. **Orientation**: yaw from the IMU's own estimate :math:`\psi_i` plus the heading
   correction :math:`\psi_c` that the start pose and each manway fix set (a 6-axis IMU
   has no absolute heading). Roll and pitch :math:`\phi, \theta` are the estimator's own:
   propagated by the gyro's Euler rates, then drawn toward the base's tilt over the plate
   while three or four stance feet press on one known plate, which is level (the normal of
   the plane through the feet in the base frame; millimetres over 0.4 m, about 0.2 deg),
   with time constant ``tilt_time_constant``, else toward the IMU's own roll and pitch with
   ``imu_tilt_time_constant`` (which bounds the gyro's drift during a transition). The IMU
   filter's tilt error (a degree, changing within a second) would otherwise move the
   kinematic foot positions by millimetres at every step.
   :math:`R = R_z(\psi_i + \psi_c) R_y(\theta) R_x(\phi)`.
3. **Contacts**: the feet the running behaviour schedules in stance (:class:`ContactPlan`,
   which the mission fills from the gait or the library entry each tick) and whose force
   sensor reads at least ``min_foot_force``.
4. **Base position and velocity**: :class:`~player.estimation.LinearKalmanFilter`.

The state is then ``q = (p, R, encoders, wheel 0)`` and ``v = (R^T v, gyro, encoder
rates, 0)``: the passive roller's angle is not measured, and nothing in the player uses
it (the roller is a cylinder about its axle).

**Anchoring** (:meth:`EstimatedStateSource.correct`): a manway measurement gives the base
pose relative to the manway, whose place in the tray frame the column file gives; the
rigid correction that maps the measured manway onto it is applied to the whole estimate
(base, feet, velocity and heading), so the drift is reset where the paper measures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from models import robot_description as rd
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw
from player.backends.state_source import StateSource
from player.control.leg_kinematics import LegKinematics
from player.estimation.estimator_config import EstimatorConfig
from player.estimation.linear_kalman_filter import LinearKalmanFilter
from player.exceptions import EstimatorError
from player.messages import Measurement, RobotState

_LEG_JOINTS = ("hip", "thigh", "calf")
TILT_TIME_CONSTANT = 0.02  # [s] of the correction of roll and pitch by the feet
GYRO_BIAS_TIME_CONSTANT = 20.0  # [s] of the gyro bias learnt from the stance feet
GYRO_BIAS_PERIOD = 0.01  # [s] between two of its updates
MIN_RATE_INTERVAL = 60.0  # [s] between two manway fixes that learn the heading drift rate
IMU_TILT_TIME_CONSTANT = 5.0  # [s] of their correction by the IMU's filter, else


@dataclass
class ContactPlan:
    """What the running behaviour schedules: refilled in place by the mission each tick.

    Attributes:
        stance: (4,) bool, the feet planned in stance (FL, FR, RL, RR).
        plate_height: [m] world height of the plate the stance feet stand on, one for all
            or one per foot (4,) (a transition between trays), or None when unknown.
    """

    stance: np.ndarray = field(default_factory=lambda: np.ones(4, dtype=bool))
    plate_height: float | np.ndarray | None = None


@dataclass(frozen=True, slots=True)
class StartPose:
    """Where the robot is put down: the estimate's origin (the mission file's start pose).

    Attributes:
        x, y: [m] base position in the world.
        yaw: [rad] base heading in the world.
        plate_height: [m] height of the plate it stands on.
    """

    x: float
    y: float
    yaw: float
    plate_height: float


class EstimatedStateSource(StateSource):
    """Base pose and twist from the IMU, the encoders and the foot sensors.

    Args:
        robot: the robot model.
        start: where the robot starts.
        config: the filter's noise, gates and fault bounds.
        plan: the contact plan the mission refills (default: four feet on the start plate).
        tilt_time_constant: [s] how fast the stance feet's view of the plate corrects the
            gyro-propagated roll and pitch.
        imu_tilt_time_constant: [s] how fast the IMU's own roll and pitch do, when the
            feet cannot.

    Attributes:
        filter: the Kalman filter.
        heading_correction: [rad] :math:`\\psi_c`, added to the IMU's heading.
        heading_rate: [rad/s] the IMU's heading drift learnt from the manway fixes.
    """

    def __init__(
        self,
        robot: RobotModel,
        start: StartPose,
        config: EstimatorConfig | None = None,
        plan: ContactPlan | None = None,
        tilt_time_constant: float = TILT_TIME_CONSTANT,
        imu_tilt_time_constant: float = IMU_TILT_TIME_CONSTANT,
    ) -> None:
        self.robot, self.start = robot, start
        self.filter = LinearKalmanFilter(config or EstimatorConfig())
        self.plan = plan or ContactPlan(plate_height=start.plate_height)
        self.heading_correction = 0.0
        self.heading_rate = 0.0  # [rad/s] the IMU's heading drift, learnt from the fixes
        self.min_rate_interval = MIN_RATE_INTERVAL
        self._last_fix: float | None = None
        self.legs = tuple(LegKinematics.from_robot_model(robot, leg) for leg in rd.LEG_NAMES)
        names = robot.actuated_joint_names
        self._leg_motor = [
            [names.index(f"{leg}_{part}_joint") for part in _LEG_JOINTS] for leg in rd.LEG_NAMES
        ]
        self._act_q = np.array([robot.joint_q_index(n) for n in names])
        self._act_v = np.asarray(robot.actuated_v_indices)
        self._feet_b = np.zeros((4, 3))
        self._feet_v = np.zeros((4, 3))
        self._shank_rates = np.zeros((4, 3))  # [rad/s] each shank relative to the base
        self._rolled = [[0.0, 0.0] for _ in range(4)]  # [m] each centre's x-y travel since
        # touch-down, world
        self._feet_point_b = np.zeros((4, 3))
        self._feet_point_v = np.zeros((4, 3))
        self._rotation = np.eye(3)
        self._contact = np.ones(4, dtype=bool)
        self._time = 0.0
        self._dt = 0.0
        self._measurement: Measurement | None = None
        self._last_state: RobotState | None = None
        self.gyro_bias = np.zeros(3)  # [rad/s] the gyro's bias, learnt from the feet
        self.gyro_bias_time_constant = GYRO_BIAS_TIME_CONSTANT
        self._gyro = np.zeros(3)  # [rad/s] the gyro's reading less its bias, base frame
        self._bias_time = 0.0  # [s] since the bias was last learnt
        self._rigid = np.zeros((12, 6))  # the feet's rigid-motion equations (below)
        self._rigid_rhs = np.zeros(12)
        self.repeats = 0  # measurements that repeated the last one's time (no new reading)
        self.tilt_time_constant = tilt_time_constant
        self.imu_tilt_time_constant = imu_tilt_time_constant
        self._roll = self._pitch = 0.0  # [rad] the estimate's base roll and pitch (ZYX)

    # ----------------------------------------------------------------- StateSource
    def reset(self, measurement: Measurement) -> RobotState:
        """Start at the start pose: heading from ``start.yaw``, height from the legs."""
        start = self.start
        imu_yaw = yaw_from_xyzw(measurement.imu.orientation)
        self.heading_correction = math.remainder(start.yaw - imu_yaw, math.tau)
        self._dt = -1.0  # start the tilt from the IMU, or at once from the feet
        np.subtract(measurement.imu.angular_velocity, self.gyro_bias, out=self._gyro)
        rotation = self._legs_and_rotation(measurement)
        feet_in_world_rel = self._feet_b @ rotation.T  # (4, 3) feet minus base, world axes
        foot_z = start.plate_height + self.filter.config.foot_radius
        z = foot_z - float(np.mean(feet_in_world_rel[:, 2]))
        position = np.array([start.x, start.y, z])
        self.filter.reset(position, np.zeros(3), position + feet_in_world_rel)
        self._rolled = [[0.0, 0.0] for _ in range(4)]
        self._time = measurement.time
        self._measurement = measurement
        return self._state(measurement, rotation)

    def update(self, measurement: Measurement) -> RobotState:
        """The estimate at ``measurement.time``.

        A measurement of the same time as the last one is no new reading (a robot link
        repeats its last state when a packet is missing; the safety layer counts those):
        the last state is returned again, and ``repeats`` counts it.

        Raises:
            EstimatorError: a reading is unusable, time went backwards, or the estimate
                diverged (the message names it).
        """
        dt = measurement.time - self._time
        if dt == 0.0 and self._last_state is not None:
            self.repeats += 1
            return self._last_state
        if not dt > 0.0:
            raise EstimatorError(
                f"measurement time {measurement.time} s is before the last one {self._time} s"
            )
        self._time, self._dt = measurement.time, dt
        self._measurement = measurement
        np.subtract(measurement.imu.angular_velocity, self.gyro_bias, out=self._gyro)
        rotation = self._legs_and_rotation(measurement)
        plan = self.plan
        np.copyto(self._contact, plan.stance)
        self._roll_feet(rotation, self._gyro, dt)
        self.filter.update(
            dt,
            rotation,
            measurement.imu.linear_acceleration,
            self._gyro,
            self._feet_point_b,
            self._feet_point_v,
            self._contact,
            plan.plate_height,
            measurement.foot_force,
        )
        self._learn_gyro_bias(measurement, dt)
        return self._state(measurement, rotation)

    # -------------------------------------------------------------------- anchoring
    def correct(self, yaw: float, pivot_in_world: np.ndarray, shift_in_world: np.ndarray) -> None:
        """Apply a rigid correction of the horizontal plane to the whole estimate.

        A world point :math:`x` becomes :math:`R_z(\\text{yaw})(x - c) + c + s` with
        :math:`c` = ``pivot_in_world`` (2,) [m] and :math:`s` = ``shift_in_world`` (2,)
        [m]; velocities turn by ``yaw`` [rad]; the heading correction grows by ``yaw``.
        The covariance is kept (the fix is far more precise than the drift it removes).

        The IMU's heading drifts at a nearly constant rate (its gyro's residual bias), so
        a fix ``min_rate_interval`` or more after the last one also learns the rate: the
        yaw still needed, over the time since, is added to ``heading_rate``, which turns the
        heading correction from then on.
        """
        now = self._time
        if self._last_fix is not None and now - self._last_fix >= self.min_rate_interval:
            self.heading_rate += yaw / (now - self._last_fix)
        self._last_fix = now
        c, s = math.cos(yaw), math.sin(yaw)
        turn = np.array([[c, -s], [s, c]])
        kf = self.filter
        pivot = np.asarray(pivot_in_world, dtype=float)[:2]
        shift = np.asarray(shift_in_world, dtype=float)[:2]
        base = kf.position_base_in_world.copy()
        velocity = kf.velocity_base_in_world.copy()
        feet = kf.position_feet_in_world.copy()
        base[:2] = turn @ (base[:2] - pivot) + pivot + shift
        velocity[:2] = turn @ velocity[:2]
        feet[:, :2] = (feet[:, :2] - pivot) @ turn.T + pivot + shift
        kf.reset(base, velocity, feet, covariance=kf.covariance.copy())
        self.heading_correction = math.remainder(self.heading_correction + yaw, math.tau)

    def restate(self) -> RobotState:
        """The state of the last measurement again, after a :meth:`correct`."""
        if self._measurement is None:
            raise EstimatorError("EstimatedStateSource.restate before reset")
        self._dt = 0.0
        return self._state(self._measurement, self._legs_and_rotation(self._measurement))

    # ---------------------------------------------------------------------- helpers
    def _legs_and_rotation(self, measurement: Measurement) -> np.ndarray:
        """Fill the feet (base frame) and their joint velocities; return R (3, 3)."""
        q, dq = measurement.joint_position.tolist(), measurement.joint_velocity.tolist()
        for i, (leg, motors) in enumerate(zip(self.legs, self._leg_motor, strict=True)):
            a, b, c = motors
            points = leg.points(q[a], q[b], q[c])
            self._feet_b[i] = points[4]
            j1, j2, j3 = leg.jacobian(points)
            d1, d2, d3 = dq[a], dq[b], dq[c]
            self._feet_v[i] = (
                j1[0] * d1 + j2[0] * d2 + j3[0] * d3,
                j1[1] * d1 + j2[1] * d2 + j3[1] * d3,
                j1[2] * d1 + j2[2] * d2 + j3[2] * d3,
            )
            # the shank's rate relative to the base: hip about x, thigh and knee about the
            # hip-turned y axis
            pitch_rate = d2 + d3
            self._shank_rates[i] = (d1, math.cos(q[a]) * pitch_rate, math.sin(q[a]) * pitch_rate)
        x, y, z, w = measurement.imu.orientation.tolist()
        rotation = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        imu_roll, imu_pitch, imu_yaw = pin.rpy.matrixToRpy(rotation).tolist()
        dt = self._dt
        if dt == 0.0:  # restate: the same instant again
            roll, pitch = self._roll, self._pitch
        elif dt < 0.0:  # reset: start from the IMU
            roll, pitch = imu_roll, imu_pitch
        else:  # the gyro's Euler rates (ZYX)
            roll, pitch = self._roll, self._pitch
            wx, wy, wz = self._gyro.tolist()
            sin_r, cos_r = math.sin(roll), math.cos(roll)
            roll += dt * (wx + math.tan(pitch) * (sin_r * wy + cos_r * wz))
            pitch += dt * (cos_r * wy - sin_r * wz)
        tilt = self._kinematic_tilt(measurement.foot_force)
        if tilt is not None:  # the level plate under the feet
            step = 1.0 if dt < 0.0 else min(dt / self.tilt_time_constant, 1.0)
            roll += step * (tilt[0] - roll)
            pitch += step * (tilt[1] - pitch)
        elif dt > 0.0:  # else drawn slowly to the IMU's filter (bounds the gyro's drift)
            step = min(dt / self.imu_tilt_time_constant, 1.0)
            roll += step * (imu_roll - roll)
            pitch += step * (imu_pitch - pitch)
        self._roll, self._pitch = roll, pitch
        if dt > 0.0:
            self.heading_correction += self.heading_rate * dt
        rotation = pin.rpy.rpyToMatrix(roll, pitch, imu_yaw + self.heading_correction)
        self._rotation = rotation
        return rotation

    def _roll_feet(self, rotation: np.ndarray, gyro: np.ndarray, dt: float) -> None:
        """Take out of each stance foot's kinematics the rolling of its sphere.

        A foot sphere of radius :math:`r` rolling without slipping on the plate moves its
        centre at :math:`v_c = \\omega_s \\times r e_z` (world), :math:`\\omega_s = R(\\omega
        + \\omega_{s/b})` the shank's rate: about :math:`r / l` of the distance walked
        (7 % on the A1) that a filter taking the centre as fixed would lose. The point
        :math:`p_c - s`, with :math:`s = \\int v_c\\,dt` since touch-down, is fixed; the
        filter is given it, in the base frame, and its velocity.
        """
        radius = self.filter.config.foot_radius
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation.tolist()
        gx, gy, gz = gyro.tolist()
        rolled, contact = self._rolled, self._contact.tolist()
        feet_b, feet_v = self._feet_b.tolist(), self._feet_v.tolist()
        points, velocities = [], []
        for i, (sx_b, sy_b, sz_b) in enumerate(self._shank_rates.tolist()):
            wx, wy, wz = sx_b + gx, sy_b + gy, sz_b + gz  # the shank's rate, base frame
            vx = radius * (r10 * wx + r11 * wy + r12 * wz)  # v_c = omega_world x r e_z
            vy = -radius * (r00 * wx + r01 * wy + r02 * wz)
            travel = rolled[i]
            if contact[i]:
                travel[0] += vx * dt
                travel[1] += vy * dt
            else:
                travel[0] = travel[1] = 0.0
            sx, sy = travel
            (px, py, pz), (ux, uy, uz) = feet_b[i], feet_v[i]
            # in the base frame: p_b - R^T s and J qdot - R^T v_c
            points.append(
                (px - r00 * sx - r10 * sy, py - r01 * sx - r11 * sy, pz - r02 * sx - r12 * sy)
            )
            velocities.append(
                (ux - r00 * vx - r10 * vy, uy - r01 * vx - r11 * vy, uz - r02 * vx - r12 * vy)
            )
        self._feet_point_b[:] = points
        self._feet_point_v[:] = velocities

    def _learn_gyro_bias(self, measurement: Measurement, dt: float) -> None:
        """Learn the gyro's bias from the base's rate that the stance feet imply.

        Three or four pressing stance feet, each a point fixed in the world (after the
        rolling correction), give the base's velocity and angular velocity in the base
        frame by least squares, :math:`v_b + \\omega \\times p_i + u_i = 0` (:math:`p_i`,
        :math:`u_i` the fixed point and its velocity relative to the base); the gyro's
        reading minus that :math:`\\omega` is its bias, low-passed with
        ``gyro_bias_time_constant``. Untreated, a bias of 0.1 deg/s makes the feet's
        velocity measurement, :math:`-R(\\omega \\times p_i + u_i)`, err by half a mm/s
        (0.3 m under the base), which the filter integrates: 5 cm over a tray's walk.
        """
        self._bias_time += dt
        if self._bias_time < GYRO_BIAS_PERIOD:
            return
        elapsed, self._bias_time = self._bias_time, 0.0
        pressing = self.plan.stance & (measurement.foot_force >= self.filter.config.min_foot_force)
        feet = np.flatnonzero(pressing)
        if feet.size < 3:
            return
        A, b = self._rigid, self._rigid_rhs
        A.fill(0.0)
        for row, i in enumerate(feet.tolist()):
            x, y, z = self._feet_point_b[i].tolist()
            r = 3 * row
            A[r : r + 3, 0:3] = np.eye(3)
            # omega x p = -[p]x omega
            A[r : r + 3, 3:6] = ((0.0, z, -y), (-z, 0.0, x), (y, -x, 0.0))
            b[r : r + 3] = -self._feet_point_v[i]
        n = 3 * feet.size
        solution = np.linalg.lstsq(A[:n], b[:n], rcond=None)[0]
        step = min(elapsed / self.gyro_bias_time_constant, 1.0)
        observed = measurement.imu.angular_velocity - solution[3:6]  # this instant's bias
        self.gyro_bias += step * (observed - self.gyro_bias)

    def _kinematic_tilt(self, foot_force: np.ndarray) -> tuple[float, float] | None:
        """Roll and pitch [rad] of the base over the plate under three or four pressing
        stance feet (the plate is level), or None when fewer press on one known plate."""
        plan = self.plan
        if plan.plate_height is None:
            return None
        pressing = plan.stance & (foot_force >= self.filter.config.min_foot_force)
        if np.ndim(plan.plate_height):  # per foot: the pressing ones must share one plate
            heights = np.asarray(plan.plate_height)[pressing]
            if heights.size and float(heights.max() - heights.min()) > 1e-3:
                return None
        flags = pressing.tolist()
        feet = self._feet_b.tolist()
        if all(flags):  # the diagonals of the four: FL - RR and FR - RL
            u = [feet[0][k] - feet[3][k] for k in range(3)]
            w = [feet[1][k] - feet[2][k] for k in range(3)]
        elif sum(flags) == 3:
            a, b, c = (foot for foot, on in zip(feet, flags, strict=True) if on)
            u = [b[k] - a[k] for k in range(3)]
            w = [c[k] - a[k] for k in range(3)]
        else:
            return None
        nx = u[1] * w[2] - u[2] * w[1]
        ny = u[2] * w[0] - u[0] * w[2]
        nz = u[0] * w[1] - u[1] * w[0]
        norm = math.copysign(math.sqrt(nx * nx + ny * ny + nz * nz), nz)  # normal up
        return math.atan2(ny / norm, nz / norm), math.asin(max(-1.0, min(1.0, -nx / norm)))

    def _state(self, measurement: Measurement, rotation: np.ndarray) -> RobotState:
        state = self._make_state(measurement, rotation)
        self._last_state = state
        return state

    def _make_state(self, measurement: Measurement, rotation: np.ndarray) -> RobotState:
        robot = self.robot
        q = np.zeros(robot.nq)
        v = np.zeros(robot.nv)
        q[:3] = self.filter.position_base_in_world
        q[3:7] = pin.Quaternion(rotation).coeffs()
        q[self._act_q] = measurement.joint_position
        v[:3] = rotation.T @ self.filter.velocity_base_in_world
        v[3:6] = self._gyro
        v[self._act_v] = measurement.joint_velocity
        return RobotState(time=measurement.time, q=q, v=v)
