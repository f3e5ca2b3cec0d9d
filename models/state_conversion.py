"""Conversion between pinocchio's and MuJoCo's state vectors for the same robot.

pinocchio: ``q = [p (3), quat xyzw (4), joints]``, ``v = [v_base_in_base, omega_base_in_base,
joint rates]``. MuJoCo (free joint): ``qpos = [p (3), quat wxyz (4), joints]``,
``qvel = [v_base_in_world, omega_base_in_base, joint rates]``, joints in MuJoCo's order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from models.robot_model import RobotModel
from models.rotations import rotation_from_xyzw


@dataclass(frozen=True, slots=True)
class StateConversion:
    """Index maps between the two orders.

    Attributes:
        mj_of_pin: for each pinocchio joint (in its order), the index of that joint among
            MuJoCo's non-root joints.
        qpos_offset: index in MuJoCo's qpos of the robot's free joint.
        qvel_offset: index in MuJoCo's qvel of the robot's free joint.
    """

    mj_of_pin: np.ndarray
    qpos_offset: int = 0
    qvel_offset: int = 0
    # Gather maps, MuJoCo vector -> pinocchio vector, for a single take per conversion.
    _q_from_qpos: np.ndarray = field(init=False, repr=False, compare=False)
    _v_from_qvel: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        joints = np.asarray(self.mj_of_pin)
        object.__setattr__(
            self, "_q_from_qpos", np.concatenate(([0, 1, 2, 4, 5, 6, 3], 7 + joints))
        )
        object.__setattr__(self, "_v_from_qvel", np.concatenate((np.arange(6), 6 + joints)))

    @classmethod
    def from_names(
        cls,
        robot: RobotModel,
        mujoco_joint_names: list[str],
        qpos_offset: int = 0,
        qvel_offset: int = 0,
    ) -> StateConversion:
        """Build the maps from MuJoCo's joint names (root excluded)."""
        position = {name: k for k, name in enumerate(mujoco_joint_names)}
        missing = [n for n in robot.joint_names if n not in position]
        if missing:
            raise ValueError(f"MuJoCo model lacks joints {missing}")
        return cls(np.array([position[n] for n in robot.joint_names]), qpos_offset, qvel_offset)

    @classmethod
    def from_mujoco(
        cls, robot: RobotModel, model: mujoco.MjModel, root_joint: str = "root"
    ) -> StateConversion:
        """Build the maps for a compiled MuJoCo model whose robot has free joint ``root_joint``."""
        root = model.joint(root_joint).id
        names = [model.joint(j).name for j in range(root + 1, root + 1 + len(robot.joint_names))]
        conversion = cls.from_names(
            robot, names, int(model.jnt_qposadr[root]), int(model.jnt_dofadr[root])
        )
        return conversion

    def q_to_qpos(self, q: np.ndarray) -> np.ndarray:
        """pinocchio q -> the robot's slice of MuJoCo qpos."""
        qpos = np.empty_like(q)
        qpos[:3] = q[:3]
        qpos[3] = q[6]
        qpos[4:7] = q[3:6]
        qpos[7 + self.mj_of_pin] = q[7:]
        return qpos

    def qpos_to_q(self, qpos: np.ndarray) -> np.ndarray:
        """The robot's slice of MuJoCo qpos -> pinocchio q."""
        return qpos.take(self._q_from_qpos)

    def qvel_to_v(self, qvel: np.ndarray, q: np.ndarray) -> np.ndarray:
        """MuJoCo qvel -> pinocchio v (the base's linear velocity rotated into the base)."""
        v = qvel.take(self._v_from_qvel)
        v[:3] = _rotate_to_body(q[3:7], v[:3])
        return v

    def v_to_qvel(self, v: np.ndarray, q: np.ndarray) -> np.ndarray:
        """pinocchio v -> MuJoCo qvel."""
        qvel = np.empty_like(v)
        qvel[:3] = rotation_from_xyzw(q[3:7]) @ v[:3]
        qvel[3:6] = v[3:6]
        qvel[6 + self.mj_of_pin] = v[6:]
        return qvel

    def joint_to_mujoco(self, values: np.ndarray) -> np.ndarray:
        """Per-joint vector in pinocchio order -> MuJoCo order."""
        out = np.empty_like(values)
        out[self.mj_of_pin] = values
        return out


def _rotate_to_body(quat: np.ndarray, vector: np.ndarray) -> tuple[float, float, float]:
    """R^T u for the rotation of the quaternion (xyzw, any norm) and u (3,), in floats."""
    x, y, z, w = quat.tolist()
    ux, uy, uz = vector.tolist()
    scale = 2.0 / (x * x + y * y + z * z + w * w)  # also normalises the quaternion
    xx, yy, zz = scale * x * x, scale * y * y, scale * z * z
    xy, xz, yz = scale * x * y, scale * x * z, scale * y * z
    wx, wy, wz = scale * w * x, scale * w * y, scale * w * z
    return (
        (1.0 - yy - zz) * ux + (xy + wz) * uy + (xz - wy) * uz,
        (xy - wz) * ux + (1.0 - xx - zz) * uy + (yz + wx) * uz,
        (xz + wy) * ux + (yz - wx) * uy + (1.0 - xx - yy) * uz,
    )
