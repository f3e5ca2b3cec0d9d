"""Typed messages passed between the player's parts (frozen, slotted, numpy arrays).

The seam with a robot is what a real A1 exchanges with its motor drivers: a
:class:`MotorCommand` goes down, a :class:`Measurement` comes back. Controllers read a
:class:`RobotState`, which a :class:`player.backends.StateSource` makes from measurements.
Arrays are per motor in ``RobotModel.actuated_joint_names`` order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class RobotState:
    """State of the robot as the controllers see it, pinocchio conventions.

    Attributes:
        time: [s] since the backend's reset.
        q: configuration (nq,): base position [m] in world, base quaternion xyzw, joints.
        v: velocity (nv,): base linear [m/s] and angular [rad/s] velocity in the base frame,
            joint rates.
    """

    time: float
    q: np.ndarray
    v: np.ndarray


MOTOR_COMMAND_FIELDS = ("q", "dq", "kp", "kd", "tau")  # MotorCommand's fields, in order


@dataclass(frozen=True, slots=True)
class MotorCommand:
    """One period's command for every motor, as the A1's motor drivers take it.

    The driver applies, at its own rate, from its own encoder readings ``q_m, dq_m``:

    .. math:: \\tau_m = \\mathrm{clip}\\big(\\tau + k_p (q - q_m) + k_d (\\dot q - \\dot q_m),
              \\pm\\tau_{max}\\big)

    so joint impedance can run on the drivers. Pure torque control is ``kp = kd = 0``;
    damping is ``kp = 0, dq = 0, tau = 0, kd > 0``. The arrays are owned by the controller
    that fills them (refilled in place each tick).

    Attributes:
        q: (n_act,) [rad or m] target positions.
        dq: (n_act,) [rad/s or m/s] target rates.
        kp: (n_act,) [N m / rad or N / m] position gains.
        kd: (n_act,) [N m s / rad or N s / m] rate gains.
        tau: (n_act,) [N m or N] feed-forward torques.
    """

    q: np.ndarray
    dq: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    tau: np.ndarray

    @classmethod
    def zeros(cls, n_act: int) -> MotorCommand:
        """A command of ``n_act`` motors that applies no torque."""
        return cls(*(np.zeros(n_act) for _ in range(5)))

    @classmethod
    def torque(cls, tau: np.ndarray) -> MotorCommand:
        """Pure torque control: the given torques (n_act,) [N m or N], no gains."""
        command = cls.zeros(np.asarray(tau).size)
        command.tau[:] = tau
        return command

    @classmethod
    def damping(cls, kd: np.ndarray) -> MotorCommand:
        """Pure damping with gains ``kd`` (n_act,) [N m s / rad or N s / m]."""
        command = cls.zeros(np.asarray(kd).size)
        command.kd[:] = kd
        return command

    def demanded_torque(
        self, q_measured: np.ndarray, dq_measured: np.ndarray, out: np.ndarray, scratch: np.ndarray
    ) -> np.ndarray:
        """The torque (n_act,) the driver would apply before its clip, into ``out``.

        Args:
            q_measured: (n_act,) [rad or m] encoder positions.
            dq_measured: (n_act,) [rad/s or m/s] encoder rates.
            out: (n_act,) buffer written and returned.
            scratch: (n_act,) work buffer.
        """
        np.subtract(self.q, q_measured, out=out)
        out *= self.kp
        np.subtract(self.dq, dq_measured, out=scratch)
        scratch *= self.kd
        out += scratch
        out += self.tau
        return out


@dataclass(frozen=True, slots=True)
class ImuReading:
    """What the trunk's IMU measures, in the IMU (= base) frame.

    Attributes:
        orientation: (4,) quaternion xyzw of the base in the world (the IMU's own filter).
        angular_velocity: (3,) [rad/s] gyroscope, base frame.
        linear_acceleration: (3,) [m/s^2] accelerometer (specific force), base frame.
    """

    orientation: np.ndarray
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray


@dataclass(frozen=True, slots=True)
class Measurement:
    """What the robot measures in one period.

    Attributes:
        time: [s] since the backend's reset.
        joint_position: (n_act,) [rad or m] encoders.
        joint_velocity: (n_act,) [rad/s or m/s] encoder rates.
        joint_torque: (n_act,) [N m or N] torques the drivers applied.
        imu: the trunk IMU.
        foot_force: (4,) [N] foot contact sensors, FL, FR, RL, RR.
        true_state: the simulator's exact state (simulation only; ``None`` on a robot).
        operator_stop: the operator holds the robot's emergency stop (the A1 remote's
            :data:`~player.backends.a1_remote.EMERGENCY_STOP_BUTTONS`): the safety layer
            latches damping.
    """

    time: float
    joint_position: np.ndarray
    joint_velocity: np.ndarray
    joint_torque: np.ndarray
    imu: ImuReading
    foot_force: np.ndarray
    true_state: RobotState | None = None
    operator_stop: bool = False


@dataclass(frozen=True, slots=True)
class SupportContacts:
    """What holds the robot up at one instant, as only a simulator can tell (world frame).

    The robot's supports are the library contacts (``FL_foot`` ... ``wheel_contact``) in
    the order of ``SimulationBackend.contact_geoms()``.

    Attributes:
        com_in_world: (3,) [m] the robot's centre of mass.
        points_in_world: (M, 3) [m] each contact between a robot geom and the world.
        normal_forces: (M,) [N] the normal force each carries.
        support_of_contact: (M,) int, the support whose geom makes each contact, or -1 (a
            geom that makes no library contact: trunk, boom, ...).
        support_positions_in_world: (S, 3) [m] each support's geom centre (a foot sphere's
            centre, the wheel's axle).
    """

    com_in_world: np.ndarray
    points_in_world: np.ndarray
    normal_forces: np.ndarray
    support_of_contact: np.ndarray
    support_positions_in_world: np.ndarray
