"""MuJoCo models built from the one robot description and the column geometry.

The robot's bodies, inertias and joints come from the URDF of
:mod:`models.robot_description` (MuJoCo's own URDF importer reads it); actuators, rotor
inertias, sites and the camera come from that module's tables. The column's plates are
built as four convex prisms each (the plate with its rectangular hole cut out).

MuJoCo conventions differ from pinocchio's: the free joint's qpos quaternion is wxyz and
its linear velocity is in the world frame; see :mod:`models.state_conversion`.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from models import robot_description as rd
from models.column import ColumnGeometry
from models.robot_model import RobotModel
from models.state_conversion import StateConversion

TIMESTEP = 0.001  # [s] simulation step, the control period of the player
ROOT_JOINT = "root"
WHEEL_JOINT = "arm_wheel_joint"  # the roller wheel's free (unactuated) joint
IMU_SITE = "imu"  # the trunk IMU's site, with the sensor imu_accelerometer
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0  # robot geoms collide with the world, not each other
WORLD_CONTYPE, WORLD_CONAFFINITY = 0, 1
CAMERA_WIDTH, CAMERA_HEIGHT = 320, 288  # [px] Azure-Kinect-class depth, NFOV 2x2 binned
CAMERA_FOVY = 65.0  # [deg] vertical field of view of that mode
PLATE_RGBA = (0.62, 0.64, 0.66, 1.0)
STUD_RGBA = (0.85, 0.75, 0.2, 1.0)
ARC_SEGMENTS = 96  # polygon segments approximating the plate's circular rim


def _robot_urdf_for_mujoco() -> str:
    """The robot URDF without mesh visuals (MuJoCo cannot read COLLADA)."""
    root = ET.fromstring(rd.robot_urdf())
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            link.remove(visual)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(
        extension,
        "compiler",
        fusestatic="true",
        discardvisual="false",
        balanceinertia="false",
        boundmass="0",
        boundinertia="0",
    )
    return ET.tostring(root, encoding="unicode")


def _rpy_to_quat_wxyz(rpy: tuple[float, float, float]) -> np.ndarray:
    quat = np.zeros(4)
    matrix = np.zeros(9)
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rotation = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    matrix[:] = rotation.ravel()
    mujoco.mju_mat2Quat(quat, matrix)
    return quat


@functools.cache
def _robot() -> RobotModel:
    """The robot model, read here only (names, limits, a standing pose): built once, as
    loading its meshes takes about a second."""
    return RobotModel()


def robot_spec() -> mujoco.MjSpec:
    """The robot alone as an ``MjSpec``: free root joint, motors, rotor inertias, sites."""
    spec = mujoco.MjSpec.from_string(_robot_urdf_for_mujoco())
    spec.modelname = "a1_roller_arm"
    trunk = spec.body(rd.BASE_FRAME)
    trunk.add_freejoint(name=ROOT_JOINT)
    armature = rd.armature_by_joint()
    robot = _robot()
    for name in robot.joint_names:
        joint = spec.joint(name)
        joint.armature = armature[name]
        if name == WHEEL_JOINT:
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.damping = [1e-4, 0.0, 0.0]  # [N m s / rad] bearing friction of the free wheel
    for name in robot.actuated_joint_names:
        limit = robot.effort_limit_by_name[name]
        spec.add_actuator(
            name=name.removesuffix("_joint"),
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[-limit, limit],
        )
    for k, geom in enumerate(spec.geoms):
        body = geom.parent.name
        geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
        geom.condim = 3
        geom.name = f"{body}_geom" if body in rd.FOOT_FRAMES else f"{body}_geom{k}"
        geom.rgba = [0.95, 0.45, 0.1, 1.0] if body.startswith("arm") else [0.3, 0.3, 0.32, 1.0]
    # Frames without mass become sites on the body that carries them.
    for foot in rd.FOOT_FRAMES:
        spec.body(foot).add_site(
            name=foot, size=[rd.FOOT_RADIUS * 0.5] * 3, rgba=[0.1, 0.6, 1.0, 1.0]
        )
    spec.body(rd.WHEEL_CONTACT_FRAME).add_site(name=rd.WHEEL_CONTACT_FRAME, size=[0.008] * 3)
    camera_body = spec.body(rd.CAMERA_FRAME)
    camera_body.add_site(name=rd.CAMERA_FRAME, size=[0.01] * 3)
    # MuJoCo cameras look along their -z with y up: the optical frame turned by pi about x.
    camera_body.add_camera(
        name=rd.CAMERA_FRAME,
        quat=[0.0, 1.0, 0.0, 0.0],
        fovy=CAMERA_FOVY,
        resolution=[CAMERA_WIDTH, CAMERA_HEIGHT],
    )
    # The A1's IMU sits at the trunk origin (its URDF's imu_link, removed as a dummy link).
    trunk.add_site(name=IMU_SITE, size=[0.01] * 3)
    spec.add_sensor(
        name="imu_accelerometer",
        type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=IMU_SITE,
    )
    # Foot contact sensors: the normal force of contacts inside a sphere around each foot.
    for foot in rd.FOOT_FRAMES:
        spec.body(foot).add_site(
            name=f"{foot}_touch", size=[rd.FOOT_RADIUS * 1.5] * 3, rgba=[0.0, 0.0, 0.0, 0.0]
        )
        spec.add_sensor(
            name=f"{foot}_force",
            type=mujoco.mjtSensor.mjSENS_TOUCH,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{foot}_touch",
        )
    return spec


def _clip(polygon: list[np.ndarray], normal: np.ndarray, offset: float) -> list[np.ndarray]:
    """Keep the part of a convex polygon where ``normal . p >= offset`` (Sutherland-Hodgman)."""
    result = []
    for k, current in enumerate(polygon):
        previous = polygon[k - 1]
        inside_now, inside_before = normal @ current >= offset, normal @ previous >= offset
        if inside_now != inside_before:
            t = (offset - normal @ previous) / (normal @ (current - previous))
            result.append(previous + t * (current - previous))
        if inside_now:
            result.append(current)
    return result


def plate_pieces(column: ColumnGeometry, index: int) -> list[np.ndarray]:
    """The plate of tray ``index`` as four convex polygons (k, 2) [m], world x-y.

    In the manway frame (u along the long side, w along the short side) the pieces are
    w >= W/2, w <= -W/2, and the two ends |w| < W/2 with u >= L/2 or u <= -L/2.
    """
    manway = column.trays[index].manway
    center = np.asarray(column.center)
    angles = np.linspace(0.0, 2 * math.pi, ARC_SEGMENTS, endpoint=False)
    disk = [center + column.tray_radius * np.array([math.cos(a), math.sin(a)]) for a in angles]
    c, s = math.cos(manway.yaw), math.sin(manway.yaw)
    u, w = np.array([c, s]), np.array([-s, c])
    hole = center + np.asarray(manway.center_in_tray)
    half_l, half_w = manway.length / 2, manway.width / 2
    cuts = [
        [(w, w @ hole + half_w)],
        [(-w, -(w @ hole) + half_w)],
        [(u, u @ hole + half_l), (w, w @ hole - half_w), (-w, -(w @ hole) - half_w)],
        [(-u, -(u @ hole) + half_l), (w, w @ hole - half_w), (-w, -(w @ hole) - half_w)],
    ]
    pieces = []
    for planes in cuts:
        polygon = disk
        for normal, offset in planes:
            polygon = _clip(polygon, normal, offset)
        pieces.append(np.array(polygon))
    return pieces


def add_column(spec: mujoco.MjSpec, column: ColumnGeometry) -> None:
    """Add the column's plates, studs and wall to ``spec``'s world body."""
    world = spec.worldbody
    friction = [column.friction, 0.005, 0.0001]
    for tray in column.trays:
        for k, polygon in enumerate(plate_pieces(column, tray.index)):
            top = np.column_stack([polygon, np.full(len(polygon), tray.height)])
            bottom = top - [0.0, 0.0, column.plate_thickness]
            mesh_name = f"tray{tray.index}_plate{k}"
            spec.add_mesh(name=mesh_name, uservert=np.vstack([top, bottom]).ravel().tolist())
            world.add_geom(
                name=mesh_name,
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=mesh_name,
                contype=WORLD_CONTYPE,
                conaffinity=WORLD_CONAFFINITY,
                friction=friction,
                rgba=list(PLATE_RGBA),
                condim=3,
            )
        for k, (x, y) in enumerate(tray.studs):
            world.add_geom(
                name=f"tray{tray.index}_stud{k}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[column.stud_radius, column.stud_height / 2, 0.0],
                pos=[
                    column.center[0] + x,
                    column.center[1] + y,
                    tray.height + column.stud_height / 2,
                ],
                contype=0,
                conaffinity=0,
                rgba=list(STUD_RGBA),
            )
    # The shell of the column, for the eye and the camera only.
    n_wall = 32
    wall_top = column.trays[0].height + column.tray_spacing  # [m]
    wall_bottom = column.trays[-1].height - column.tray_spacing  # [m]
    wall_radius = column.tray_radius + 0.01
    for k in range(n_wall):
        angle = 2 * math.pi * k / n_wall
        world.add_geom(
            name=f"wall{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.005, wall_radius * math.tan(math.pi / n_wall), (wall_top - wall_bottom) / 2],
            pos=[
                column.center[0] + wall_radius * math.cos(angle),
                column.center[1] + wall_radius * math.sin(angle),
                (wall_top + wall_bottom) / 2,
            ],
            quat=_rpy_to_quat_wxyz((0.0, 0.0, angle)).tolist(),
            contype=0,
            conaffinity=0,
            rgba=[0.5, 0.52, 0.55, 0.25],
            group=2,
        )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 3, 0.1],
        pos=[column.center[0], column.center[1], wall_bottom],
        rgba=[0.3, 0.3, 0.3, 1],
        contype=WORLD_CONTYPE,
        conaffinity=WORLD_CONAFFINITY,
        friction=friction,
    )
    world.add_light(
        name="top_light",
        pos=[column.center[0], column.center[1], wall_top],
        dir=[0, 0, -1],
        diffuse=[0.8, 0.8, 0.8],
    )


def scene_spec(column: ColumnGeometry) -> mujoco.MjSpec:
    """The column with the robot standing on its top tray at ``column.robot_start``.

    The keyframe ``stand`` holds that initial state.
    """
    spec = robot_spec()
    spec.modelname = "column_inspection"
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 576
    add_column(spec, column)
    robot = _robot()
    conversion = StateConversion.from_mujoco(robot, spec.compile(), ROOT_JOINT)
    x, y, yaw = column.robot_start
    q = robot.standing_configuration(
        column.center[0] + x, column.center[1] + y, yaw, ground_height=column.trays[0].height
    )
    spec.add_key(name="stand", qpos=conversion.q_to_qpos(q).tolist())
    return spec


def build_scene(column: ColumnGeometry) -> mujoco.MjModel:
    """Compile the scene of :func:`scene_spec`."""
    return scene_spec(column).compile()


def contact_geom_names(model: mujoco.MjModel) -> dict[str, tuple[str, ...]]:
    """The robot geoms of each library contact (``FL_foot`` ... ``wheel_contact``).

    A foot is its sphere geom (``<foot>_geom``); the wheel contact is every geom of the body
    that the arm's wheel joint moves (the roller wheel).
    """
    names: dict[str, tuple[str, ...]] = {foot: (f"{foot}_geom",) for foot in rd.FOOT_FRAMES}
    wheel_body = model.joint(WHEEL_JOINT).bodyid[0]
    names[rd.WHEEL_CONTACT_FRAME] = tuple(
        model.geom(g).name for g in range(model.ngeom) if model.geom_bodyid[g] == wheel_body
    )
    return names
