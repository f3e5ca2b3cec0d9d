"""Every CasADi quantity equals pinocchio's at 50 random states (max abs error 1e-8)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from models.robot_description import BASE_FRAME, FOOT_FRAMES, WHEEL_CONTACT_FRAME
from tests.trajopt.dynamics.conftest import TOLERANCE, RandomState, as_array
from trajopt.dynamics import RobotDynamics

CONTACT_FRAMES = (*FOOT_FRAMES, WHEEL_CONTACT_FRAME)


def link_frames(robot: RobotModel) -> tuple[str, ...]:
    """Every link origin (pinocchio BODY frames), trunk, feet and wheel contact included."""
    return tuple(f.name for f in robot.model.frames if f.type == pin.FrameType.BODY)


def max_error(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def full_mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def test_link_frames_cover_the_named_frames(robot: RobotModel) -> None:
    names = link_frames(robot)
    assert {BASE_FRAME, *CONTACT_FRAMES} <= set(names)
    carried = {robot.model.frames[robot.model.getFrameId(n)].parentJoint for n in names}
    assert carried == set(range(1, robot.model.njoints))  # every moving link has its origin


def test_dynamics_terms(robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]):
    model, data = robot.model, robot.model.createData()
    errors = {"M": 0.0, "h": 0.0, "g": 0.0, "rnea": 0.0, "com": 0.0}
    for s in states:
        errors["M"] = max(
            errors["M"], max_error(dynamics.mass_matrix(s.q), full_mass_matrix(model, data, s.q))
        )
        errors["h"] = max(
            errors["h"],
            max_error(
                as_array(dynamics.nonlinear_effects(s.q, s.v)),
                pin.nonLinearEffects(model, data, s.q, s.v),
            ),
        )
        errors["g"] = max(
            errors["g"],
            max_error(
                as_array(dynamics.generalized_gravity(s.q)),
                pin.computeGeneralizedGravity(model, data, s.q),
            ),
        )
        errors["rnea"] = max(
            errors["rnea"],
            max_error(
                as_array(dynamics.inverse_dynamics(s.q, s.v, s.a)),
                pin.rnea(model, data, s.q, s.v, s.a),
            ),
        )
        errors["com"] = max(
            errors["com"],
            max_error(as_array(dynamics.center_of_mass(s.q)), pin.centerOfMass(model, data, s.q)),
        )
    assert max(errors.values()) < TOLERANCE, errors


def test_mass_matrix_holds_the_armature(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    armature = robot.model.armature
    assert armature.max() > 0.0  # the model has rotor inertias, so the check can fail
    q = states[0].q
    M = np.array(dynamics.mass_matrix(q))
    model = robot.model.copy()
    model.armature[:] = 0.0
    M_bare = full_mass_matrix(model, model.createData(), q)
    assert max_error(M - M_bare, np.diag(armature)) < TOLERANCE


def test_forward_dynamics_consistency(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    """pinocchio's ABA equals solve(M, tau - h) with the CasADi M and h."""
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(3)
    worst = 0.0
    for s in states:
        tau = rng.normal(scale=20.0, size=robot.nv)
        M = np.array(dynamics.mass_matrix(s.q))
        h = as_array(dynamics.nonlinear_effects(s.q, s.v))
        a = np.linalg.solve(M, tau - h)
        a_ref = pin.aba(model, data, s.q, s.v, tau)
        worst = max(worst, max_error(a, a_ref) / max(1.0, np.abs(a_ref).max()))
    assert worst < TOLERANCE


def test_frame_placements(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    model, data = robot.model, robot.model.createData()
    names = link_frames(robot)
    positions = dynamics.frame_positions(names)
    worst = 0.0
    for s in states:
        pin.framesForwardKinematics(model, data, s.q)
        P = np.array(positions(s.q))
        for k, name in enumerate(names):
            oMf = data.oMf[model.getFrameId(name)]
            p, R = dynamics.frame_placement(name)(s.q)
            worst = max(
                worst,
                max_error(as_array(p), oMf.translation),
                max_error(R, oMf.rotation),
                max_error(P[:, k], oMf.translation),
            )
    assert worst < TOLERANCE


def test_frame_jacobians_and_drift(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    model, data = robot.model, robot.model.createData()
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    worst = {"J": 0.0, "J3": 0.0, "drift": 0.0, "dJ v": 0.0}
    for s in states:
        pin.forwardKinematics(model, data, s.q, s.v, np.zeros(robot.nv))
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobiansTimeVariation(model, data, s.q, s.v)
        for name in link_frames(robot):
            fid = model.getFrameId(name)
            J = pin.getFrameJacobian(model, data, fid, lwa)
            drift = as_array(dynamics.frame_drift(name)(s.q, s.v))
            worst["J"] = max(worst["J"], max_error(dynamics.frame_jacobian(name)(s.q), J))
            worst["J3"] = max(
                worst["J3"], max_error(dynamics.frame_linear_jacobian(name)(s.q), J[:3])
            )
            worst["drift"] = max(
                worst["drift"],
                max_error(drift, pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector),
            )
            worst["dJ v"] = max(
                worst["dJ v"],
                max_error(drift, pin.getFrameJacobianTimeVariation(model, data, fid, lwa) @ s.v),
            )
    assert max(worst.values()) < TOLERANCE, worst


def test_contact_kinematics_stacks_the_frames(
    dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    contacts = dynamics.contact_kinematics(CONTACT_FRAMES)
    s = states[1]
    P, J, drift = (np.array(x) for x in contacts(s.q, s.v))
    for k, name in enumerate(CONTACT_FRAMES):
        assert max_error(P[:, k], as_array(dynamics.frame_placement(name)(s.q)[0])) == 0.0
        assert max_error(J[3 * k : 3 * k + 3], dynamics.frame_linear_jacobian(name)(s.q)) == 0.0
        assert (
            max_error(
                drift[3 * k : 3 * k + 3, 0], as_array(dynamics.frame_drift(name)(s.q, s.v))[:3]
            )
            == 0.0
        )


def test_integrate_and_difference(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState]
) -> None:
    model = robot.model
    worst = {"integrate": 0.0, "difference": 0.0, "round trip": 0.0}
    for s, other in zip(states, states[1:] + states[:1], strict=True):
        dv = s.v * s.dt
        q_next = as_array(dynamics.integrate(s.q, dv))
        worst["integrate"] = max(
            worst["integrate"], max_error(q_next, pin.integrate(model, s.q, dv))
        )
        worst["difference"] = max(
            worst["difference"],
            max_error(
                as_array(dynamics.difference(s.q, other.q)), pin.difference(model, s.q, other.q)
            ),
        )
        worst["round trip"] = max(
            worst["round trip"], max_error(as_array(dynamics.difference(s.q, q_next)), dv)
        )
    assert max(worst.values()) < TOLERANCE, worst


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 1e-3, 3.0])
def test_integrate_and_difference_near_small_angles(
    robot: RobotModel, dynamics: RobotDynamics, states: list[RandomState], angle: float
) -> None:
    """Both sides of the Taylor switch agree with pinocchio."""
    s = states[2]
    dv = s.v * s.dt
    dv[3:6] *= angle / np.linalg.norm(dv[3:6])
    q_next = pin.integrate(robot.model, s.q, dv)
    assert max_error(as_array(dynamics.integrate(s.q, dv)), q_next) < TOLERANCE
    assert max_error(as_array(dynamics.difference(s.q, q_next)), dv) < TOLERANCE
