"""``MujocoBackend``: the column scene in MuJoCo, driven like the A1's motor drivers.

Each control period runs ``substeps`` physics steps; before each one the backend applies
every motor's command from the simulated encoders, as the real drivers do,

.. math:: \\tau_m = \\mathrm{clip}\\big(\\tau + k_p (q - q_m) + k_d (\\dot q - \\dot q_m),
          \\pm\\tau_{max}\\big),

and after the last one returns what the robot's sensors read (encoders, applied torques,
the trunk IMU, the foot contact sensors) together with the simulator's exact state. The
IMU's orientation and rate are the exact base state; its accelerometer and the foot
forces come from MuJoCo's sensors, which are computed before the last integration step
(one physics step, 1 ms, old: a real sensor's latency is of that order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from models.column import ColumnGeometry
from models.mujoco_scene import ROOT_JOINT, build_scene, contact_geom_names
from models.robot_model import RobotModel
from models.state_conversion import StateConversion
from player.backends.base import (
    DAMPING,
    check_command_shape,
    check_finite,
    check_state,
    describe_bad_command,
)
from player.backends.imu_noise import ImuNoiseConfig, ImuNoiseModel
from player.backends.mujoco_camera import MujocoDepthCamera
from player.backends.simulation import SimulationBackend
from player.exceptions import BackendError
from player.indexing import as_slice
from player.messages import (
    MOTOR_COMMAND_FIELDS,
    ImuReading,
    Measurement,
    MotorCommand,
    RobotState,
    SupportContacts,
)


@dataclass(frozen=True, slots=True)
class MujocoBackendConfig:
    """Settings of the simulated robot."""

    damping: float = DAMPING  # [N m s / rad or N s / m] joint damping applied by ``damp``
    substeps: int = 1  # physics steps per control period
    camera_seed: int = 0  # seed of the depth camera's noise
    # Deliver only what the real robot measures: no ``Measurement.true_state``, and the IMU
    # with the bias and noise of ``imu_noise`` (the player must then run on an estimator).
    measured_only: bool = False
    imu_noise: ImuNoiseConfig = field(default_factory=ImuNoiseConfig)
    imu_seed: int = 0  # seed of the IMU's noise


class MujocoBackend(SimulationBackend):
    """The simulated robot in the column.

    Args:
        column: the column to simulate.
        robot: the robot model (pinocchio side).
        config: backend settings.
    """

    def __init__(
        self,
        column: ColumnGeometry,
        robot: RobotModel,
        config: MujocoBackendConfig = MujocoBackendConfig(),
    ) -> None:
        self.column = column
        self.robot = robot
        self.config = config
        self.model = build_scene(column)
        self.data = mujoco.MjData(self.model)
        self.dt = self.model.opt.timestep * config.substeps
        self.conversion = StateConversion.from_mujoco(robot, self.model, ROOT_JOINT)
        names = robot.actuated_joint_names
        self.actuator_ids = np.array(
            [self.model.actuator(n.removesuffix("_joint")).id for n in names]
        )
        ids = self.actuator_ids
        consecutive = ids.size > 0 and bool(np.all(np.diff(ids) == 1))
        # A slice writes ctrl without fancy indexing when the actuators are in joint order.
        self._ctrl: slice | np.ndarray = slice(ids[0], ids[-1] + 1) if consecutive else ids
        joints = [self.model.joint(n).id for n in names]
        self._qpos = as_slice(np.array([self.model.jnt_qposadr[j] for j in joints]))
        self._dof = as_slice(np.array([self.model.jnt_dofadr[j] for j in joints]))
        # The motors' entries of the pinocchio q and v (views when consecutive).
        self._act_q = as_slice(np.array([robot.joint_q_index(n) for n in names]))
        self._act_v = as_slice(np.asarray(robot.actuated_v_indices))
        self._n = len(names)
        self.tau_max = robot.tau_max
        self._tau_min = -self.tau_max
        n_act = len(names)
        self._tau = np.zeros(n_act)
        self._scratch = np.zeros(n_act)
        self._damping = MotorCommand.damping(np.full(n_act, config.damping))
        sensor = self.model.sensor
        accelerometer = sensor("imu_accelerometer")
        self._accelerometer = slice(int(accelerometer.adr[0]), int(accelerometer.adr[0]) + 3)
        self._feet = np.array([int(sensor(f"{f}_force").adr[0]) for f in robot.foot_frames])
        # Supports (library contacts, ``contact_geoms`` order): the support of each geom
        # (-1: none), and the average of each support's geom centres as one product.
        support_geoms = [
            [self.model.geom(g).id for g in geoms]
            for geoms in contact_geom_names(self.model).values()
        ]
        self._support_of_geom = np.full(self.model.ngeom, -1)
        self._support_geoms = np.array([g for geoms in support_geoms for g in geoms])
        self._support_average = np.zeros((len(support_geoms), self._support_geoms.size))
        first = 0
        for s, geoms in enumerate(support_geoms):
            self._support_of_geom[geoms] = s
            self._support_average[s, first : first + len(geoms)] = 1.0 / len(geoms)
            first += len(geoms)
        self._root_body = int(self.model.joint(ROOT_JOINT).bodyid[0])
        self._contact_force = np.zeros(6)
        self._started = False
        self._imu_noise = (
            ImuNoiseModel(config.imu_noise, config.imu_seed) if config.measured_only else None
        )
        self.depth_camera: MujocoDepthCamera | None = MujocoDepthCamera(
            robot, self.model, self.data, config.camera_seed
        )

    # ------------------------------------------------------------------ the robot's seam
    def reset(self) -> Measurement:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("stand").id)
        mujoco.mj_forward(self.model, self.data)
        self._started = True
        return self.measure()

    def step(self, command: MotorCommand) -> Measurement:
        if not self._started:
            raise BackendError("MujocoBackend.step called before reset")
        check_command_shape(command, self._n)
        data, tau = self.data, self._tau
        for _ in range(self.config.substeps):
            command.demanded_torque(data.qpos[self._qpos], data.qvel[self._dof], tau, self._scratch)
            # NaN or inf in any field of the command makes the demanded torque non-finite.
            if not math.isfinite(float(tau.sum())):
                self._check(command)
            np.minimum(np.maximum(tau, self._tau_min, out=tau), self.tau_max, out=tau)
            data.ctrl[self._ctrl] = tau
            mujoco.mj_step(self.model, data)
        return self.measure()

    def damp(self) -> Measurement:
        return self.step(self._damping)

    def push(self, force_in_world: np.ndarray) -> None:
        """Apply ``force_in_world`` [N] (3,) at the trunk's centre of mass from now on (zeros
        to stop): a disturbance for testing what the player does when shoved. Simulation
        only."""
        force = np.asarray(force_in_world, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise BackendError(f"push: expected a finite force (3,) [N], got {force!r}")
        self.data.xfrc_applied[self._root_body, :3] = force

    def close(self) -> None:
        """Release the depth camera's OpenGL context."""
        if self.depth_camera is not None:
            self.depth_camera.close()

    def _check(self, command: MotorCommand) -> None:
        check_command_shape(command, self._n)
        # A sum is finite only if every entry is (the cheap test; the exact one if it fails).
        if all(math.isfinite(float(getattr(command, n).sum())) for n in MOTOR_COMMAND_FIELDS):
            return
        fields = np.array([getattr(command, name) for name in MOTOR_COMMAND_FIELDS])
        if not np.all(np.isfinite(fields)):
            raise BackendError(describe_bad_command(fields, f"{self._n} finite values needed"))

    # ------------------------------------------------------------------- measurement
    def true_state(self) -> RobotState:
        """The simulator's exact state, in pinocchio conventions, checked."""
        q = self.conversion.qpos_to_q(self.data.qpos)
        v = self.conversion.qvel_to_v(self.data.qvel, q)
        check_state(q, v)
        return RobotState(time=float(self.data.time), q=q, v=v)

    def measure(self) -> Measurement:
        """What the robot's sensors read now, with the exact state beside it (unless
        ``measured_only``: then the IMU is noisy and the exact state withheld; the
        simulation's :meth:`true_state` still judges the robot)."""
        data = self.data
        truth = self.true_state()  # checked: q and v finite
        q, v, sensors = truth.q, truth.v, data.sensordata
        if not math.isfinite(float(sensors.sum())):
            check_finite(("sensordata", sensors))
        accelerometer = sensors[self._accelerometer].copy()
        if self._imu_noise is None:
            imu = ImuReading(q[3:7], v[3:6], accelerometer)
        else:
            imu = ImuReading(*self._imu_noise.apply(q[3:7], v[3:6], accelerometer, self.dt))
        return Measurement(
            time=truth.time,
            joint_position=q[self._act_q],
            joint_velocity=v[self._act_v],
            joint_torque=data.actuator_force[self.actuator_ids],
            imu=imu,
            foot_force=sensors[self._feet],
            true_state=None if self._imu_noise is not None else truth,
        )

    # ---------------------------------------------------------------- simulation only
    def set_state(self, q: np.ndarray, v: np.ndarray) -> Measurement:
        check_state(q, v)
        self.data.qpos[:] = self.conversion.q_to_qpos(q)
        self.data.qvel[:] = self.conversion.v_to_qvel(v, q)
        mujoco.mj_forward(self.model, self.data)
        self._started = True
        return self.measure()

    def contacts_with_world(self) -> list[tuple[str, str]]:
        _, robot, world = self._world_contacts()
        name = self.model.geom
        pairs = set(zip(robot.tolist(), world.tolist(), strict=True))
        return sorted((name(r).name, name(w).name) for r, w in pairs)

    def contact_geoms(self) -> dict[str, tuple[str, ...]]:
        return contact_geom_names(self.model)

    def body_touches_world(self, body: str) -> bool:
        _, robot, _ = self._world_contacts()
        return bool(np.any(self.model.geom_bodyid[robot] == self.model.body(body).id))

    def support_contacts(self) -> SupportContacts:
        index, robot, _ = self._world_contacts()
        model, data, force = self.model, self.data, self._contact_force
        normal = np.empty(index.size)
        for k, i in enumerate(index.tolist()):
            mujoco.mj_contactForce(model, data, i, force)  # contact frame: normal first
            normal[k] = force[0]
        supports = self._support_average @ data.geom_xpos[self._support_geoms]
        return SupportContacts(
            com_in_world=data.subtree_com[self._root_body].copy(),
            points_in_world=data.contact.pos[index],
            normal_forces=normal,
            support_of_contact=self._support_of_geom[robot],
            support_positions_in_world=supports,
        )

    def _world_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The contacts between a robot geom and a world geom now: their indices in
        ``data.contact``, their robot geoms and their world geoms, (M,) int each."""
        geoms = self.data.contact.geom  # (ncon, 2)
        on_world = self.model.geom_bodyid[geoms] == 0
        first = on_world[:, 1] & ~on_world[:, 0]  # geom1 is the robot's
        index = np.flatnonzero(first | (on_world[:, 0] & ~on_world[:, 1]))
        robot = np.where(first, geoms[:, 0], geoms[:, 1])[index]
        world = np.where(first, geoms[:, 1], geoms[:, 0])[index]
        return index, robot, world
