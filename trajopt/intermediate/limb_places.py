"""Where each limb of a configuration is, from pinocchio: the MIQP's data read off the model.

A limb's *contact point* is its foot sphere's centre (legs) or the roller wheel's centre
(arm); it *rests on a plate* when its lowest point (centre minus radius) is within
:data:`ON_PLATE_TOLERANCE` of a plate's top and its x-y is on that plate (not over the
hole). Joints per limb: a leg's hip, thigh and calf; the arm's yaw, pitch, extension and
wrist (the wheel's spin is passive and left out).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from models import RobotModel
from models.robot_description import ARM_JOINTS, FOOT_RADIUS, LEG_NAMES, WHEEL_RADIUS
from models.rotations import yaw_from_xyzw
from trajopt.intermediate.sequence_problem import LIMBS, SequenceProblem
from trajopt.scene import ManwayScene

ON_PLATE_TOLERANCE = 0.005  # [m]
WHEEL_BODY = "arm_wheel"
ARM_LIMB_JOINTS = tuple(j.name for j in ARM_JOINTS if j.effort > 0.0)


def limb_joint_names(limb: str) -> tuple[str, ...]:
    """The joints that move limb ``limb`` (one of :data:`LIMBS`)."""
    if limb == "wheel":
        return ARM_LIMB_JOINTS
    return tuple(f"{limb}_{part}_joint" for part in ("hip", "thigh", "calf"))


def limb_q_indices(robot: RobotModel, limb: str) -> np.ndarray:
    """Indices in q of ``limb``'s joints."""
    return np.array([robot.joint_q_index(n) for n in limb_joint_names(limb)])


def limb_points(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """[m] (5, 3) contact points of the limbs (LIMBS order) of configuration ``q``."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    wheel = data.oMf[robot.model.getFrameId(WHEEL_BODY)].translation
    feet = [data.oMf[robot.frame_id(f"{leg}_foot")].translation for leg in LEG_NAMES]
    return np.array([wheel, *feet])


def limb_radii() -> np.ndarray:
    """[m] (5,) the radius below each contact point (wheel, then feet)."""
    return np.array([WHEEL_RADIUS] + [FOOT_RADIUS] * 4)


def on_plate(points: np.ndarray, scene: ManwayScene) -> np.ndarray:
    """(5,) which contact points rest on a plate: the upper (top at z = 0, hole
    ``|x| < L/2, |y| < w/2`` in the manway frame) or the lower (top at z = -s)."""
    bottom = points[:, 2] - limb_radii()
    over_hole = (np.abs(points[:, 0]) < scene.hole_length / 2) & (
        np.abs(points[:, 1]) < scene.hole_width / 2
    )
    upper = (np.abs(bottom) <= ON_PLATE_TOLERANCE) & ~over_hole
    lower = np.abs(bottom + scene.spacing) <= ON_PLATE_TOLERANCE
    return upper | lower


def base_pose(q: np.ndarray) -> np.ndarray:
    """[m, m, rad] (3,) base x, y, yaw of ``q``."""
    return np.array([q[0], q[1], yaw_from_xyzw(q[3:7])])


def _in_base(point: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = point[:2] - pose[:2]
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])


def _com_in_base(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    q0 = q.copy()
    q0[:7] = (0, 0, 0, 0, 0, 0, 1)
    return np.asarray(pin.centerOfMass(robot.model, robot.model.createData(), q0))[:2]


def sequence_problem(
    name: str,
    robot: RobotModel,
    scene: ManwayScene,
    q_start: np.ndarray,
    q_target: np.ndarray,
    reach_margin: float = 0.08,
    wheel_reach_margin: float = 0.03,
) -> tuple[
    SequenceProblem, list[np.ndarray], list[np.ndarray], list[tuple[np.ndarray, np.ndarray]]
]:
    """The MIQP's data for going from ``q_start`` to ``q_target`` (manway frame).

    The reach box of a limb is the bounding box of its start and target contact points
    that rest on a plate (base frame, about its anchor) grown by ``reach_margin`` [m]
    (``wheel_reach_margin`` for the wheel: the folded arm cannot lift a wheel off a point
    close under its pivot, so the base may not move far over it); the continuous stage
    checks the real reach by inverse kinematics.

    Returns:
        The problem, and per limb its start joints, target joints and joint limits.
    """
    points_start, points_target = limb_points(robot, q_start), limb_points(robot, q_target)
    pose_start, pose_target = base_pose(q_start), base_pose(q_target)
    plate_start, plate_target = on_plate(points_start, scene), on_plate(points_target, scene)
    stand = robot.standing_configuration()
    anchors = limb_points(robot, stand)[:, :2]
    anchors[0] = [
        robot.model.jointPlacements[robot.model.getJointId(ARM_LIMB_JOINTS[0])].translation[i]
        for i in (0, 1)
    ]
    low = np.zeros((len(LIMBS), 2))
    high = np.zeros((len(LIMBS), 2))
    joints_start, joints_target, limits = [], [], []
    com0 = _com_in_base(robot, q_start)
    shift = np.zeros((len(LIMBS), 2))
    for i, limb in enumerate(LIMBS):
        offsets = np.array(
            [
                _in_base(points_start[i], pose_start) - anchors[i],
                _in_base(points_target[i], pose_target) - anchors[i],
            ]
        )
        plate = np.array([plate_start[i], plate_target[i]])
        if plate.any():
            offsets = offsets[plate]
        margin = wheel_reach_margin if limb == "wheel" else reach_margin
        low[i], high[i] = offsets.min(axis=0) - margin, offsets.max(axis=0) + margin
        idx = limb_q_indices(robot, limb)
        joints_start.append(q_start[idx].copy())
        joints_target.append(q_target[idx].copy())
        limits.append((robot.model.lowerPositionLimit[idx], robot.model.upperPositionLimit[idx]))
        q_moved = q_start.copy()
        q_moved[idx] = q_target[idx]
        shift[i] = _com_in_base(robot, q_moved) - com0
    problem = SequenceProblem(
        name=name,
        base_start=pose_start,
        base_target=pose_target,
        limb_start=points_start[:, :2].copy(),
        limb_target=points_target[:, :2].copy(),
        start_on_plate=plate_start,
        target_on_plate=plate_target,
        anchor_in_base=anchors,
        reach_low=low,
        reach_high=high,
        com_in_base_start=com0,
        com_shift_in_base=shift,
    )
    return problem, joints_start, joints_target, limits
