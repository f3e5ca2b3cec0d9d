"""The robot's one source of truth: the Unitree A1 plus the roller arm, as a URDF string.

The A1 comes unchanged from example-robot-data (masses, inertias, joint ranges, 33.5 N m
and 21 rad/s limits). The roller arm, the sensor frames and the rotor inertias are added
here from the tables below. pinocchio loads the URDF directly; MuJoCo loads the same URDF
(see :mod:`models.mujoco_scene`) and adds actuators, sites and a camera from these same
tables, so the two can never disagree on the physics.

Arm layout (trunk frame: x forward, y left, z up), 5 DOF and 4 actuators::

    trunk --fixed--> arm_base --yaw(z)--> arm_turret --pitch(y)--> arm_boom
          --extend(x, lead screw)--> arm_slider --wrist(y)--> arm_fork
          --wheel(y, passive)--> arm_wheel

The yaw, pitch and wrist joints are driven by A1-class motors; the extension by a motor
turning a lead screw (a linear force actuator here); the roller wheel spins freely.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from models.exceptions import RobotModelError

LEG_NAMES = ("FL", "FR", "RL", "RR")  # front-left, front-right, rear(back)-left, rear-right
FOOT_FRAMES = tuple(f"{leg}_foot" for leg in LEG_NAMES)
FOOT_RADIUS = 0.02  # [m] radius of the A1's foot sphere (from its URDF)
BASE_FRAME = "trunk"
WHEEL_CONTACT_FRAME = "wheel_contact"
CAMERA_FRAME = "depth_camera"
WHEEL_RADIUS = 0.04  # [m]
LEG_ARMATURE = 0.01  # [kg m^2] reflected rotor inertia, ~1.2e-4 kg m^2 rotor x 9.1^2 gearing


@dataclass(frozen=True, slots=True)
class ArmJoint:
    """One joint of the roller arm and the link it moves.

    Attributes:
        name: joint name.
        kind: ``"revolute"`` or ``"prismatic"``.
        parent: parent link.
        child: child link.
        origin: [m] joint position in the parent link frame.
        axis: joint axis in the child frame.
        lower: [rad or m] lower position limit.
        upper: [rad or m] upper position limit.
        effort: [N m or N] actuator limit; 0 marks a passive joint.
        velocity: [rad/s or m/s] speed limit.
        armature: [kg m^2 or kg] reflected rotor inertia added on the joint's diagonal.
        mass: [kg] mass of the child link.
        com: [m] centre of mass of the child link in its frame.
        box: [m] (length along x, y, z) of the child link's collision box, centred on com;
            for the wheel, (radius, width, 0) of a cylinder about y.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    effort: float
    velocity: float
    armature: float
    mass: float
    com: tuple[float, float, float]
    box: tuple[float, float, float]


ARM_MOUNT_IN_TRUNK = (0.10, 0.0, 0.057)  # [m] top of the trunk, ahead of its centre
ARM_BASE_MASS = 0.25  # [kg] mounting bracket, lumped into the trunk

ARM_JOINTS: tuple[ArmJoint, ...] = (
    ArmJoint(
        "arm_yaw_joint",
        "revolute",
        "arm_base",
        "arm_turret",
        (0.0, 0.0, 0.015),
        (0, 0, 1),
        -1.6,
        1.6,
        33.5,
        21.0,
        LEG_ARMATURE,
        0.60,
        (0.0, 0.0, 0.025),
        (0.08, 0.08, 0.05),
    ),
    ArmJoint(
        "arm_pitch_joint",
        "revolute",
        "arm_turret",
        "arm_boom",
        (0.0, 0.0, 0.05),
        (0, 1, 0),
        -3.2,
        2.2,
        33.5,
        21.0,
        LEG_ARMATURE,
        0.90,
        (0.16, 0.0, 0.0),
        (0.35, 0.045, 0.045),
    ),
    ArmJoint(
        "arm_extend_joint",
        "prismatic",
        "arm_boom",
        "arm_slider",
        (0.0, 0.0, 0.0),
        (1, 0, 0),
        0.0,
        0.35,
        250.0,
        0.10,
        0.5,
        0.35,
        (0.20, 0.0, 0.0),
        (0.33, 0.03, 0.03),
    ),
    ArmJoint(
        "arm_wrist_joint",
        "revolute",
        "arm_slider",
        "arm_fork",
        (0.37, 0.0, 0.0),
        (0, 1, 0),
        -2.2,
        2.2,
        33.5,
        21.0,
        LEG_ARMATURE,
        0.30,
        (0.06, 0.0, 0.0),
        (0.12, 0.05, 0.03),
    ),
    ArmJoint(
        "arm_wheel_joint",
        "revolute",
        "arm_fork",
        "arm_wheel",
        (0.12, 0.0, 0.0),
        (0, 1, 0),
        -1.0e4,
        1.0e4,
        0.0,
        100.0,
        0.0,
        0.15,
        (0.0, 0.0, 0.0),
        (WHEEL_RADIUS, 0.03, 0.0),
    ),
)

# Frames without mass: (name, parent link, xyz [m], rpy [rad]).
# The camera frame is an optical frame: z along the view, x right, y down in the image.
CAMERA_PITCH = 0.55  # [rad] downward tilt of the camera's view below the trunk's x axis
Vector3 = tuple[float, float, float]
EXTRA_FRAMES: tuple[tuple[str, str, Vector3, Vector3], ...] = (
    (WHEEL_CONTACT_FRAME, "arm_fork", (0.12 + WHEEL_RADIUS, 0.0, 0.0), (0.0, 0.0, 0.0)),
    (CAMERA_FRAME, "trunk", (0.16, 0.0, 0.075), (-math.pi / 2 - CAMERA_PITCH, 0.0, -math.pi / 2)),
)


def a1_urdf_path() -> Path:
    """Location of the A1 URDF installed by the ``example-robot-data`` package."""
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise RobotModelError("example-robot-data is not installed: pip install -e .") from None
    for entry in files:
        if str(entry).endswith("a1_description/urdf/a1.urdf"):
            return Path(str(entry.locate()))
    raise RobotModelError("example-robot-data does not ship a1_description/urdf/a1.urdf")


def package_dirs() -> list[str]:
    """Directories that resolve the URDF's ``package://example-robot-data/...`` meshes."""
    share = a1_urdf_path().parents[3]  # .../share/example-robot-data/robots/a1_description/urdf
    return [str(share.parent), str(share)]


def _fmt(values: tuple[float, ...] | list[float]) -> str:
    return " ".join(repr(float(v)) for v in values)


def _box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z = size
    return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)


def _add_link(robot: ET.Element, joint: ArmJoint) -> None:
    link = ET.SubElement(robot, "link", name=joint.child)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_fmt(joint.com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(joint.mass))
    if joint.child == "arm_wheel":
        radius, width, _ = joint.box
        i_axis = 0.5 * joint.mass * radius**2
        i_diam = joint.mass * (3 * radius**2 + width**2) / 12
        ixx, iyy, izz = i_diam, i_axis, i_diam
        geometry = ("cylinder", {"radius": repr(radius), "length": repr(width)})
        rpy = (math.pi / 2, 0.0, 0.0)  # URDF cylinders run along z; the wheel axle is y
    else:
        ixx, iyy, izz = _box_inertia(joint.mass, joint.box)
        geometry = ("box", {"size": _fmt(joint.box)})
        rpy = (0.0, 0.0, 0.0)
    ET.SubElement(
        inertial, "inertia", ixx=repr(ixx), ixy="0", ixz="0", iyy=repr(iyy), iyz="0", izz=repr(izz)
    )
    for tag in ("visual", "collision"):
        element = ET.SubElement(link, tag)
        ET.SubElement(element, "origin", xyz=_fmt(joint.com), rpy=_fmt(rpy))
        shape = ET.SubElement(element, "geometry")
        ET.SubElement(shape, geometry[0], attrib=geometry[1])
        if tag == "visual":
            ET.SubElement(element, "material", name="arm_orange")


def _add_fixed(robot: ET.Element, name: str, parent: str, xyz, rpy, mass: float = 0.0) -> None:
    joint = ET.SubElement(robot, "joint", name=f"{name}_fixed", type="fixed")
    ET.SubElement(joint, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=name)
    link = ET.SubElement(robot, "link", name=name)
    if mass > 0:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0.01", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(mass))
        i = _box_inertia(mass, (0.06, 0.06, 0.02))
        ET.SubElement(
            inertial,
            "inertia",
            ixx=repr(i[0]),
            ixy="0",
            ixz="0",
            iyy=repr(i[1]),
            iyz="0",
            izz=repr(i[2]),
        )


@cache
def robot_urdf() -> str:
    """The URDF of the A1 with the roller arm, its sensor frames and its arm limits.

    The A1 part is the example-robot-data file with its dummy ``base`` and ``imu`` links
    removed, so that ``trunk`` is the root that carries the floating base.
    """
    tree = ET.parse(a1_urdf_path())
    robot = tree.getroot()
    robot.set("name", "a1_roller_arm")
    for element in list(robot):
        if element.get("name") in {"base", "floating_base", "imu_joint", "imu_link"}:
            robot.remove(element)
    material = ET.SubElement(robot, "material", name="arm_orange")
    ET.SubElement(material, "color", rgba="0.95 0.45 0.1 1")
    _add_fixed(robot, "arm_base", BASE_FRAME, ARM_MOUNT_IN_TRUNK, (0, 0, 0), ARM_BASE_MASS)
    for arm in ARM_JOINTS:
        joint = ET.SubElement(robot, "joint", name=arm.name, type=arm.kind)
        ET.SubElement(joint, "origin", xyz=_fmt(arm.origin), rpy="0 0 0")
        ET.SubElement(joint, "parent", link=arm.parent)
        ET.SubElement(joint, "child", link=arm.child)
        ET.SubElement(joint, "axis", xyz=_fmt(arm.axis))
        ET.SubElement(joint, "dynamics", damping="0", friction="0")
        ET.SubElement(
            joint,
            "limit",
            effort=repr(arm.effort),
            lower=repr(arm.lower),
            upper=repr(arm.upper),
            velocity=repr(arm.velocity),
        )
        _add_link(robot, arm)
    for name, parent, xyz, rpy in EXTRA_FRAMES:
        _add_fixed(robot, name, parent, xyz, rpy)
    ET.indent(tree)
    return ET.tostring(robot, encoding="unicode")


def armature_by_joint() -> dict[str, float]:
    """Reflected rotor inertia [kg m^2 or kg] of every non-fixed joint, by name."""
    result = {
        f"{leg}_{part}_joint": LEG_ARMATURE
        for leg in LEG_NAMES
        for part in ("hip", "thigh", "calf")
    }
    result.update({arm.name: arm.armature for arm in ARM_JOINTS})
    return result


def description_hash() -> str:
    """SHA-256 of everything that defines the robot's physics (URDF and rotor inertias).

    Trajectories are stamped with it; a changed robot makes them refuse to load.
    """
    digest = hashlib.sha256(robot_urdf().encode())
    digest.update(repr(sorted(armature_by_joint().items())).encode())
    return digest.hexdigest()
