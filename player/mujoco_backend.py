"""The MuJoCo backend: the column scene stepped at the control period."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from models.column import ColumnGeometry
from models.mujoco_scene import ROOT_JOINT, build_scene
from models.robot_model import RobotModel
from models.state_conversion import StateConversion
from player.backend import Backend, check_state
from player.exceptions import BackendError
from player.messages import RobotState


@dataclass(frozen=True, slots=True)
class MujocoBackendConfig:
    """Settings of the simulated robot."""

    damping: float = 1.0  # [N m s / rad] joint damping applied by :meth:`MujocoBackend.damp`
    substeps: int = 1  # physics steps per control period
    camera_seed: int = 0  # seed of the depth camera's noise


class MujocoBackend(Backend):
    """Simulated robot in the column; torques are clipped to the actuator limits by MuJoCo.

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
        self.actuator_ids = np.array(
            [self.model.actuator(n.removesuffix("_joint")).id for n in robot.actuated_joint_names]
        )
        ids = self.actuator_ids
        consecutive = ids.size > 0 and bool(np.all(np.diff(ids) == 1))
        # A slice writes ctrl without fancy indexing when the actuators are in joint order.
        self._ctrl: slice | np.ndarray = slice(ids[0], ids[-1] + 1) if consecutive else ids
        self._dof = np.array(
            [self.model.jnt_dofadr[self.model.joint(n).id] for n in robot.actuated_joint_names]
        )
        self._started = False
        # (renderer, noise model), made on first use: it needs an OpenGL context.
        self._camera: tuple[Any, Any] | None = None

    def depth_image(self) -> np.ndarray:
        """A noisy depth image of the robot's camera (Kinect-class noise, see perception)."""
        if self._camera is None:
            from player.perception import DepthNoiseModel, DepthRenderer

            renderer = DepthRenderer(self.model)
            noise = DepthNoiseModel(renderer.intrinsics, seed=self.config.camera_seed)
            self._camera = (renderer, noise)
        renderer, noise = self._camera
        return noise.apply(renderer.render(self.data))

    def close(self) -> None:
        """Release the depth camera's OpenGL context."""
        if self._camera is not None:
            self._camera[0].close()
            self._camera = None

    def reset(self) -> RobotState:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("stand").id)
        mujoco.mj_forward(self.model, self.data)
        self._started = True
        return self.state()

    def set_state(self, q: np.ndarray, v: np.ndarray) -> RobotState:
        """Place the simulated robot at ``q, v`` (pinocchio conventions, world frame).

        Simulation only (a real robot cannot be teleported): used to start a library
        trajectory from its first knot.
        """
        check_state(q, v)
        self.data.qpos[:] = self.conversion.q_to_qpos(q)
        self.data.qvel[:] = self.conversion.v_to_qvel(v, q)
        mujoco.mj_forward(self.model, self.data)
        self._started = True
        return self.state()

    def body_touches_world(self, body: str) -> bool:
        """Whether a geom of robot ``body`` is in contact with the world (a plate) now."""
        body_id = self.model.body(body).id
        geom_body = self.model.geom_bodyid
        for contact in self.data.contact[: self.data.ncon]:
            pair = (geom_body[contact.geom1], geom_body[contact.geom2])
            if pair in ((body_id, 0), (0, body_id)):
                return True
        return False

    def state(self) -> RobotState:
        """The current state, converted to pinocchio conventions and checked."""
        q = self.conversion.qpos_to_q(self.data.qpos)
        v = self.conversion.qvel_to_v(self.data.qvel, q)
        check_state(q, v)
        return RobotState(time=float(self.data.time), q=q, v=v)

    def step(self, tau: np.ndarray) -> RobotState:
        if not self._started:
            raise BackendError("MujocoBackend.step called before reset")
        # A sum is finite only if every entry is (the cheap test; exact one if it fails).
        if tau.shape != self.actuator_ids.shape or (
            not math.isfinite(float(tau.sum())) and not np.all(np.isfinite(tau))
        ):
            raise BackendError(
                f"motor command must be {self.actuator_ids.shape[0]} finite "
                f"torques, got shape {tau.shape} with values {tau}"
            )
        self.data.ctrl[self._ctrl] = tau
        for _ in range(self.config.substeps):
            mujoco.mj_step(self.model, self.data)
        return self.state()

    def damp(self) -> RobotState:
        tau = -self.config.damping * self.data.qvel[self._dof]
        return self.step(np.clip(tau, -self.robot.tau_max, self.robot.tau_max))
