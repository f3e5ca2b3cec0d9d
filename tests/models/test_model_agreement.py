"""pinocchio and MuJoCo load the same robot: mass, CoM, mass matrix and frames agree."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from models import robot_description as rd
from models.mujoco_scene import ROOT_JOINT, robot_spec
from models.robot_model import RobotModel
from models.state_conversion import StateConversion

N_CONFIGURATIONS = 20
TOLERANCE = 1e-6  # relative


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def mj_model() -> mujoco.MjModel:
    return robot_spec().compile()


def random_configuration(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    q = np.zeros(robot.nq)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    lower = np.maximum(robot.q_lower, -np.pi)
    upper = np.minimum(robot.q_upper, np.pi)
    q[7:] = rng.uniform(lower, upper)
    return q


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-12))


def test_total_mass(robot, mj_model):
    mass_pin = pin.computeTotalMass(robot.model)
    mass_mj = float(np.sum(mj_model.body_mass))
    assert mass_pin > 14.0  # the A1 alone is about 13.7 kg in its URDF, the arm adds more
    assert abs(mass_pin - mass_mj) / mass_pin < TOLERANCE


def test_armature_enters_both_mass_matrices(robot, mj_model):
    # The rotor inertias are part of the shared description, not left at zero.
    v_index = robot.joint_v_index("FL_thigh_joint")
    assert robot.model.armature[v_index] == pytest.approx(rd.LEG_ARMATURE)
    assert mj_model.dof_armature[mj_model.joint("FL_thigh_joint").dofadr[0]] == pytest.approx(
        rd.LEG_ARMATURE
    )


@pytest.mark.parametrize("seed", range(N_CONFIGURATIONS))
def test_random_configuration_agrees(robot, mj_model, seed):
    rng = np.random.default_rng(seed)
    q = random_configuration(robot, rng)
    conversion = StateConversion.from_mujoco(robot, mj_model, ROOT_JOINT)
    data_mj = mujoco.MjData(mj_model)
    data_mj.qpos[:] = conversion.q_to_qpos(q)
    mujoco.mj_forward(mj_model, data_mj)
    data_pin = robot.model.createData()

    # Centre of mass.
    com_pin = pin.centerOfMass(robot.model, data_pin, q)
    com_mj = data_mj.subtree_com[mj_model.body(rd.BASE_FRAME).id]
    assert relative_error(com_mj, com_pin) < TOLERANCE

    # Joint-space mass matrix, with the velocity coordinates mapped between conventions:
    # v_pin = T qvel, so M_mj = T^T M_pin T.
    M_pin = pin.crba(robot.model, data_pin, q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    M_mj = np.zeros((mj_model.nv, mj_model.nv))
    mujoco.mj_fullM(mj_model, data_mj, M_mj)
    T = np.zeros((robot.nv, mj_model.nv))
    for column in range(mj_model.nv):
        unit = np.zeros(mj_model.nv)
        unit[column] = 1.0
        T[:, column] = conversion.qvel_to_v(unit, q)
    assert relative_error(T.T @ M_pin @ T, M_mj) < TOLERANCE

    # World positions of the feet, the wheel contact point and the camera.
    pin.framesForwardKinematics(robot.model, data_pin, q)
    for frame in (*rd.FOOT_FRAMES, rd.WHEEL_CONTACT_FRAME, rd.CAMERA_FRAME):
        p_pin = data_pin.oMf[robot.frame_id(frame)].translation
        p_mj = data_mj.site_xpos[mj_model.site(frame).id]
        assert relative_error(p_mj, p_pin) < TOLERANCE, frame


def test_joint_limits_reach_mujoco(robot, mj_model):
    for name in robot.actuated_joint_names:
        actuator = mj_model.actuator(name.removesuffix("_joint"))
        limit = robot.effort_limit_by_name[name]
        assert actuator.ctrlrange.tolist() == [-limit, limit]
    for name in ("FL_calf_joint", "arm_extend_joint"):
        joint = mj_model.joint(name)
        index = robot.joint_q_index(name) - 7
        assert joint.range.tolist() == pytest.approx([robot.q_lower[index], robot.q_upper[index]])
