"""``RobotModel``: the pinocchio model of the A1 with the roller arm, plus its metadata.

Conventions (pinocchio's): ``q = [p_base_in_world (3), quat_base_to_world xyzw (4),
joints (nj)]``, ``v = [v_base_in_base (3), omega_base_in_base (3), joint rates (nj)]``.
Joint order is pinocchio's (legs FL, FR, RL, RR then the arm, wheel last).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pinocchio as pin

from models import robot_description as rd

# Nominal postures [rad, m] by joint name.
STAND_LEG = {"hip": 0.0, "thigh": 0.9, "calf": -1.8}
# The arm's walking pose: boom forward and level, retracted, fork folded back over it.
# Not laid back along the trunk: from there the boom can only reach the plate ahead by
# swinging over the top, 0.76 m above the plate, and under a tray 22 in above it cannot.
# This pose keeps the arm below 0.52 m when standing (3.6 cm under the next tray up), out
# of the depth camera's view (its top edge is level: the boom tilted 0.1 rad down shows),
# and reaches the plate ahead by lowering the boom (docs/intermediate-motions.md).
ARM_FOLDED = {
    "arm_yaw_joint": 0.0,
    "arm_pitch_joint": 0.05,
    "arm_extend_joint": 0.0,
    "arm_wrist_joint": -2.15,
    "arm_wheel_joint": 0.0,
}


@dataclass
class RobotModel:
    """The robot as pinocchio sees it, with joint order, frames, limits and a content hash.

    Attributes:
        model: pinocchio model with a free-flyer root at the trunk.
        collision_model: pinocchio geometry model of the collision primitives.
        visual_model: pinocchio geometry model of the visual meshes.
    """

    model: pin.Model = field(init=False)
    collision_model: pin.GeometryModel = field(init=False, repr=False)
    visual_model: pin.GeometryModel = field(init=False, repr=False)

    def __post_init__(self) -> None:
        urdf = rd.robot_urdf()
        self.model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
        dirs = rd.package_dirs()
        self.collision_model = pin.buildGeomFromUrdfString(
            self.model, urdf, pin.GeometryType.COLLISION, package_dirs=dirs
        )
        self.visual_model = pin.buildGeomFromUrdfString(
            self.model, urdf, pin.GeometryType.VISUAL, package_dirs=dirs
        )
        armature = rd.armature_by_joint()
        for name in self.joint_names:
            joint = self.model.joints[self.model.getJointId(name)]
            self.model.armature[joint.idx_v] = armature[name]

    # ------------------------------------------------------------------ names and indices
    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the non-root joints, in pinocchio's velocity order."""
        return tuple(self.model.names[2:])

    @cached_property
    def actuated_joint_names(self) -> tuple[str, ...]:
        """Joints with a motor (every joint but the passive roller wheel)."""
        return tuple(n for n in self.joint_names if self.effort_limit_by_name[n] > 0.0)

    @cached_property
    def effort_limit_by_name(self) -> dict[str, float]:
        """Actuator limit [N m or N] by joint name; 0 for passive joints."""
        return {
            n: float(self.model.effortLimit[self.model.joints[self.model.getJointId(n)].idx_v])
            for n in self.joint_names
        }

    @property
    def nq(self) -> int:
        """Configuration size (7 + joints)."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Velocity size (6 + joints)."""
        return self.model.nv

    @property
    def foot_frames(self) -> tuple[str, ...]:
        """Foot frame names, FL, FR, RL, RR: the centres of the foot spheres."""
        return rd.FOOT_FRAMES

    @property
    def base_frame(self) -> str:
        """The trunk frame carried by the floating base."""
        return rd.BASE_FRAME

    @property
    def wheel_contact_frame(self) -> str:
        """The wheel's contact point when the fork is normal to the surface."""
        return rd.WHEEL_CONTACT_FRAME

    @property
    def camera_frame(self) -> str:
        """The depth camera's optical frame (z along the view, x right, y down)."""
        return rd.CAMERA_FRAME

    def frame_id(self, name: str) -> int:
        """pinocchio index of a frame, with an error naming the frame if it is unknown."""
        if not self.model.existFrame(name):
            raise KeyError(f"robot model has no frame {name!r}")
        return self.model.getFrameId(name)

    def joint_q_index(self, name: str) -> int:
        """Index of joint ``name`` in q."""
        return self.model.joints[self.model.getJointId(name)].idx_q

    def joint_v_index(self, name: str) -> int:
        """Index of joint ``name`` in v."""
        return self.model.joints[self.model.getJointId(name)].idx_v

    @cached_property
    def actuated_v_indices(self) -> np.ndarray:
        """Indices in v of the actuated joints, in ``actuated_joint_names`` order."""
        return np.array([self.joint_v_index(n) for n in self.actuated_joint_names])

    @cached_property
    def selection(self) -> np.ndarray:
        """Selection matrix S (n_act, nv): ``S.T @ tau`` maps motor torques to v-space."""
        S = np.zeros((len(self.actuated_joint_names), self.nv))
        S[np.arange(S.shape[0]), self.actuated_v_indices] = 1.0
        return S

    # ------------------------------------------------------------------------------ limits
    @property
    def q_lower(self) -> np.ndarray:
        """Lower position limits (nj,) [rad or m] of the joints."""
        return self.model.lowerPositionLimit[7:].copy()

    @property
    def q_upper(self) -> np.ndarray:
        """Upper position limits (nj,) [rad or m] of the joints."""
        return self.model.upperPositionLimit[7:].copy()

    @property
    def v_max(self) -> np.ndarray:
        """Speed limits (nj,) [rad/s or m/s] of the joints."""
        return self.model.velocityLimit[6:].copy()

    @property
    def tau_max(self) -> np.ndarray:
        """Actuator limits (n_act,) [N m or N], in ``actuated_joint_names`` order."""
        return self.model.effortLimit[self.actuated_v_indices].copy()

    @cached_property
    def content_hash(self) -> str:
        """SHA-256 of the robot description; stamps every trajectory made for it."""
        return rd.description_hash()

    # ---------------------------------------------------------------------------- postures
    def joint_vector(self, values: dict[str, float]) -> np.ndarray:
        """Joint positions (nj,) from a name -> value map (missing joints are an error)."""
        missing = set(self.joint_names) - set(values)
        if missing:
            raise KeyError(f"no value for joints {sorted(missing)}")
        return np.array([values[n] for n in self.joint_names])

    def standing_joints(self) -> np.ndarray:
        """Joint positions (nj,) of the nominal stance with the arm folded."""
        values = {
            f"{leg}_{part}_joint": angle
            for leg in rd.LEG_NAMES
            for part, angle in STAND_LEG.items()
        }
        values.update(ARM_FOLDED)
        return self.joint_vector(values)

    def standing_configuration(
        self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, ground_height: float = 0.0
    ) -> np.ndarray:
        """Configuration q (nq,) standing on a plate at ``ground_height`` [m].

        The base height is set so that the lowest foot sphere just touches the plate.
        """
        q = np.zeros(self.nq)
        q[:3] = (x, y, 0.0)
        q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
        q[7:] = self.standing_joints()
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        lowest = min(data.oMf[self.frame_id(f)].translation[2] for f in self.foot_frames)
        q[2] = ground_height - lowest + rd.FOOT_RADIUS
        return q


def base_roll_pitch(q: np.ndarray) -> tuple[float, float]:
    """[rad] roll and pitch of the base of configuration ``q`` (quaternion xyzw at
    ``q[3:7]``, world frame), pinocchio's roll-pitch-yaw convention."""
    x, y, z, w = q[3:7]
    roll, pitch, _ = pin.rpy.matrixToRpy(pin.Quaternion(w, x, y, z).toRotationMatrix())
    return float(roll), float(pitch)
