"""``KinematicTree``: the numbers of a pinocchio model that the symbolic algorithms walk.

It is read from the pinocchio model itself (``model.parents``, ``model.jointPlacements``,
``model.inertias``, ``model.frames``, ``model.armature``, ``model.gravity``), never from the
URDF, so the CasADi dynamics and pinocchio describe the same robot by construction.

A body's inertia is stored about its joint frame's origin, the form in which composite
inertias add up without a division:

.. math::

    Y = \\begin{bmatrix} m I_3 & -[h]_\\times \\\\ [h]_\\times & I_o \\end{bmatrix},
    \\qquad h = m c, \\qquad I_o = I_c - m [c]_\\times^2,

with spatial vectors ordered ``[linear; angular]`` as in pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from trajopt.dynamics.exceptions import UnknownFrameError, UnsupportedJointError

JointKind = Literal["free_flyer", "revolute", "prismatic"]

_AXIS_BY_LETTER = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True, slots=True)
class JointDescription:
    """One joint of the tree and the body it carries.

    Attributes:
        name: joint name.
        kind: ``"free_flyer"``, ``"revolute"`` or ``"prismatic"``.
        parent: index of the parent joint (0 = universe).
        idx_q: first index of the joint in q.
        idx_v: first index of the joint in v.
        nq: configuration size of the joint.
        nv: velocity size of the joint.
        axis: unit axis in the joint frame (revolute and prismatic joints; zeros otherwise).
        rotation_joint_to_parent: (3, 3) rotation of the joint placement at q = 0.
        position_joint_in_parent: (3,) [m] origin of the joint frame in the parent joint frame.
        mass: [kg] mass of the body.
        first_moment: (3,) [kg m] mass times centre of mass, in the joint frame.
        inertia_about_origin: (3, 3) [kg m^2] rotational inertia about the joint frame origin.
    """

    name: str
    kind: JointKind
    parent: int
    idx_q: int
    idx_v: int
    nq: int
    nv: int
    axis: np.ndarray
    rotation_joint_to_parent: np.ndarray
    position_joint_in_parent: np.ndarray
    mass: float
    first_moment: np.ndarray
    inertia_about_origin: np.ndarray


@dataclass(frozen=True, slots=True)
class FrameDescription:
    """A frame rigidly attached to a joint.

    Attributes:
        name: frame name.
        joint: index of the joint that carries the frame.
        rotation_frame_to_joint: (3, 3) rotation of the frame in the joint frame.
        position_frame_in_joint: (3,) [m] origin of the frame in the joint frame.
    """

    name: str
    joint: int
    rotation_frame_to_joint: np.ndarray
    position_frame_in_joint: np.ndarray


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _joint_kind_and_axis(joint: pin.JointModel, name: str) -> tuple[JointKind, np.ndarray]:
    short = joint.shortname()
    if short == "JointModelFreeFlyer":
        return "free_flyer", np.zeros(3)
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        kind: JointKind = "revolute" if "Revolute" in short else "prismatic"
        return kind, np.asarray(joint.axis, dtype=float).copy()
    for prefix, kind in (("JointModelR", "revolute"), ("JointModelP", "prismatic")):
        letter = short.removeprefix(prefix)
        if short.startswith(prefix) and letter in _AXIS_BY_LETTER:
            return kind, np.array(_AXIS_BY_LETTER[letter])
    raise UnsupportedJointError(
        f"joint {name!r} has pinocchio type {short}; only free-flyer, revolute and prismatic "
        "joints (axis-aligned or unaligned) are written symbolically"
    )


@dataclass(frozen=True, slots=True)
class KinematicTree:
    """The joints, bodies and frames of a pinocchio model, in pinocchio's order.

    Attributes:
        joints: joints 1..njoints-1 of the model (index ``i`` of pinocchio is ``joints[i-1]``).
        frames: every frame of the model, by name.
        armature: (nv,) [kg m^2 or kg] rotor inertia added on the mass matrix diagonal.
        gravity: (3,) [m/s^2] gravity vector in the world frame.
        nq: configuration size.
        nv: velocity size.
    """

    joints: tuple[JointDescription, ...]
    frames: dict[str, FrameDescription]
    armature: np.ndarray
    gravity: np.ndarray
    nq: int
    nv: int

    @classmethod
    def from_pinocchio(cls, model: pin.Model) -> KinematicTree:
        """Read the tree of a pinocchio model (raises ``UnsupportedJointError``)."""
        joints = []
        for i in range(1, model.njoints):
            jm = model.joints[i]
            name = model.names[i]
            kind, axis = _joint_kind_and_axis(jm, name)
            if kind == "free_flyer" and model.parents[i] != 0:
                raise UnsupportedJointError(f"free-flyer joint {name!r} is not the root joint")
            placement = model.jointPlacements[i]
            inertia = model.inertias[i]
            c = np.asarray(inertia.lever, dtype=float).copy()
            m = float(inertia.mass)
            joints.append(
                JointDescription(
                    name=name,
                    kind=kind,
                    parent=int(model.parents[i]),
                    idx_q=int(jm.idx_q),
                    idx_v=int(jm.idx_v),
                    nq=int(jm.nq),
                    nv=int(jm.nv),
                    axis=axis,
                    rotation_joint_to_parent=np.asarray(placement.rotation).copy(),
                    position_joint_in_parent=np.asarray(placement.translation).copy(),
                    mass=m,
                    first_moment=m * c,
                    inertia_about_origin=np.asarray(inertia.inertia) - m * _skew(c) @ _skew(c),
                )
            )
        frames = {
            f.name: FrameDescription(
                name=f.name,
                joint=int(f.parentJoint),
                rotation_frame_to_joint=np.asarray(f.placement.rotation).copy(),
                position_frame_in_joint=np.asarray(f.placement.translation).copy(),
            )
            for f in model.frames
        }
        return cls(
            joints=tuple(joints),
            frames=frames,
            armature=np.asarray(model.armature, dtype=float).copy(),
            gravity=np.asarray(model.gravity.linear, dtype=float).copy(),
            nq=int(model.nq),
            nv=int(model.nv),
        )

    def joint(self, index: int) -> JointDescription:
        """Joint with pinocchio index ``index`` (>= 1)."""
        return self.joints[index - 1]

    def frame(self, name: str) -> FrameDescription:
        """Frame ``name``, with an error naming it if the model has no such frame."""
        try:
            return self.frames[name]
        except KeyError:
            raise UnknownFrameError(f"robot model has no frame {name!r}") from None

    def support(self, index: int) -> list[int]:
        """Joint indices from the root to joint ``index`` included (pinocchio indices)."""
        chain = []
        while index > 0:
            chain.append(index)
            index = self.joint(index).parent
        return chain[::-1]

    @property
    def total_mass(self) -> float:
        """[kg] mass of the whole robot."""
        return float(sum(j.mass for j in self.joints))
