"""The committed transitions checked as data, with pinocchio and numpy only.

Each file of ``library/data`` is played through tray 0 of the default column
(:func:`library.trajectory_in_world`) and checked at every knot, independently of the
optimiser (no CasADi, no trajopt): the solver's recorded success; the robot model's joint
position, speed and torque limits; the column's friction cone and non-negative normal
forces for every active contact, zero force for the others; every scheduled contact point
on the surface of its plate (:mod:`tests.library.committed_plans`) and on solid plate; the
feet still during each stance and at rest where they touch down and lift off; the wheel
rolling without slip.

A contact point is the lowest point of a foot sphere or of the wheel, ``p - r e_z``, a
material point of the calf or the wheel, with velocity ``(J_v + r [e_z]_x J_w) v``
(pinocchio's frame Jacobian, world-aligned). At a knot shared by two phases the file holds
the torques and forces of the phase that starts there; a contact of either phase touches.

Tolerances: the optimiser stops with every constraint row within ``CONSTR_VIOL_TOL``
(1e-7) in that row's units. Joint positions [rad, m] and speeds [rad/s, m/s] are rows of
their own; torques are rows ``tau / tau_max``, forces rows in units of the weight m g; a
foot's height is two rows (the foot on its stance point, the stance point on the plate).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import library
from models import RobotModel, default_column
from models.robot_description import FOOT_RADIUS, WHEEL_RADIUS
from tests.library.committed_plans import (
    CONSTR_VIOL_TOL,
    FEET,
    NAMES,
    SOLVER_SUCCESS,
    TRAY,
    WHEEL,
    contacts_at,
    phase_plates,
    phases_at,
    tray_of,
)

# the body frame whose origin is each contact's sphere or wheel centre, and its radius [m]
CONTACT_BODIES = {f: (f, FOOT_RADIUS) for f in FEET} | {WHEEL: ("arm_wheel", WHEEL_RADIUS)}


class Plan:
    """One committed trajectory in the world of tray 0, with its contact kinematics.

    Attributes:
        trajectory: the trajectory, world frame.
        plates: per phase, ``{contact: plate}``.
        points: (N, 5, 3) [m] contact points at the knots, :data:`library.CONTACT_NAMES`.
        velocities: (N, 5, 3) [m/s] their velocities.
    """

    def __init__(self, robot: RobotModel, name: str) -> None:
        column = default_column()
        self.trajectory = library.trajectory_in_world(library.load(name), column, TRAY)
        self.plates = phase_plates(self.trajectory)
        data = robot.model.createData()
        ez = np.array([0.0, 0.0, 1.0])
        n = self.trajectory.n_knots
        self.points = np.zeros((n, len(library.CONTACT_NAMES), 3))
        self.velocities = np.zeros_like(self.points)
        for j, (q, v) in enumerate(zip(self.trajectory.q, self.trajectory.v, strict=True)):
            pin.computeJointJacobians(robot.model, data, q)
            pin.updateFramePlacements(robot.model, data)
            for c, contact in enumerate(library.CONTACT_NAMES):
                frame, radius = CONTACT_BODIES[contact]
                fid = robot.frame_id(frame)
                J = pin.getFrameJacobian(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
                self.points[j, c] = data.oMf[fid].translation - radius * ez
                self.velocities[j, c] = (J[:3] + radius * pin.skew(ez) @ J[3:]) @ v

    def stored_phase(self, j: int) -> int:
        """The phase whose torques and forces knot ``j`` holds (the later one at a boundary)."""
        return phases_at(self.trajectory, float(self.trajectory.t[j]))[-1]

    def contacts(self, j: int) -> dict[str, str]:
        """``{contact: plate}`` of the contacts touching at knot ``j``."""
        return contacts_at(self.trajectory, self.plates, float(self.trajectory.t[j]))

    def stances(self) -> list[tuple[str, int, int]]:
        """(contact, first knot, last knot) of each uninterrupted stance on one plate."""
        out = []
        for contact in library.CONTACT_NAMES:
            plate_at = [self.contacts(j).get(contact) for j in range(self.trajectory.n_knots)]
            first = None
            for j, plate in enumerate(plate_at):
                if plate is not None and first is None:
                    first = j
                if first is not None and (j + 1 == len(plate_at) or plate_at[j + 1] != plate):
                    out.append((contact, first, j))
                    first = None
        return out


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module", params=NAMES)
def plan(request: pytest.FixtureRequest, robot: RobotModel) -> Plan:
    return Plan(robot, request.param)


def test_solver_reported_success(plan: Plan) -> None:
    solver = plan.trajectory.metadata.solver
    assert solver.status in SOLVER_SUCCESS, solver
    assert 0.0 <= solver.max_constraint_violation <= CONSTR_VIOL_TOL, solver


def test_joints_stay_within_position_speed_and_torque_limits(robot: RobotModel, plan: Plan) -> None:
    q, v, tau = plan.trajectory.q[:, 7:], plan.trajectory.v[:, 6:], plan.trajectory.tau
    lower, upper = robot.q_lower, robot.q_upper
    below, above = lower - q, q - upper
    k, i = np.unravel_index(np.argmax(np.maximum(below, above)), q.shape)
    assert (below <= CONSTR_VIOL_TOL).all() and (above <= CONSTR_VIOL_TOL).all(), (
        f"{robot.joint_names[i]} at {float(q[k, i])!r} at t = {plan.trajectory.t[k]:.3f} s, "
        f"limits [{lower[i]}, {upper[i]}]"
    )
    speed = np.abs(v) / robot.v_max
    worst = np.unravel_index(np.argmax(speed), speed.shape)
    assert (np.abs(v) <= robot.v_max + CONSTR_VIOL_TOL).all(), (
        f"{robot.joint_names[worst[1]]} at {speed[worst]:.6f} of its speed limit"
    )
    effort = np.abs(tau) / robot.tau_max
    worst = np.unravel_index(np.argmax(effort), effort.shape)
    assert (effort <= 1.0 + CONSTR_VIOL_TOL).all(), (
        f"{robot.actuated_joint_names[worst[1]]} at {effort[worst]:.9f} of its torque limit "
        f"at t = {plan.trajectory.t[worst[0]]:.3f} s"
    )


def test_contact_forces_lie_in_the_columns_friction_cones(robot: RobotModel, plan: Plan) -> None:
    """Every active contact pushes (f_z >= 0) within the cone of the column's friction; the
    optimiser's inscribed pyramid, two rows ``|f_x|, |f_y| <= mu / sqrt(2) f_z``, holds it
    to ``sqrt(2)`` times their tolerance."""
    mu = default_column().friction
    weight = pin.computeTotalMass(robot.model) * np.linalg.norm(robot.model.gravity.linear)
    slack = np.sqrt(2.0) * CONSTR_VIOL_TOL * weight  # [N]
    forces = plan.trajectory.contact_forces
    for j in range(plan.trajectory.n_knots):
        active = plan.trajectory.schedule.phases[plan.stored_phase(j)].active
        for c, contact in enumerate(library.CONTACT_NAMES):
            f = forces[j, c]
            where = f"{contact} at t = {plan.trajectory.t[j]:.3f} s: f = {f} N"
            if contact not in active:
                assert (f == 0.0).all(), where
                continue
            assert f[2] >= 0.0, where
            assert np.hypot(f[0], f[1]) <= mu * f[2] + slack, where


def test_scheduled_contacts_are_on_their_plates(plan: Plan) -> None:
    """Every contact point, at every knot where it is scheduled, on the top surface of its
    plate (the foot's height two rows, the wheel's one) and over solid plate, not the hole
    nor beyond the rim."""
    column = default_column()
    for j in range(plan.trajectory.n_knots):
        for contact, plate in plan.contacts(j).items():
            tray = tray_of(plate)
            point = plan.points[j, library.CONTACT_NAMES.index(contact)]
            rows = 1 if contact == WHEEL else 2
            where = f"{contact} on tray {tray} at t = {plan.trajectory.t[j]:.3f} s: {point} m"
            assert abs(point[2] - column.trays[tray].height) <= rows * CONSTR_VIOL_TOL, where
            assert column.is_on_plate(tray, point[:2]), where


def test_feet_keep_their_stance_point(plan: Plan) -> None:
    """A foot stays on one point (each knot within two rows' tolerance of the first) from
    the knot it touches down at to the knot it lifts off at."""
    for foot, first, last in plan.stances():
        if foot == WHEEL:
            continue
        c = library.CONTACT_NAMES.index(foot)
        drift = np.abs(plan.points[first : last + 1, c] - plan.points[first, c]).max()
        assert drift <= 2 * CONSTR_VIOL_TOL, (
            f"{foot} slid {drift} m between t = {plan.trajectory.t[first]:.3f} and "
            f"{plan.trajectory.t[last]:.3f} s"
        )


def test_contacts_touch_down_and_lift_off_at_rest(plan: Plan) -> None:
    """No contact lands or leaves sliding or bouncing: at rest where its stance starts and
    ends (the trajectory's first and last knots are at rest anyway)."""
    checked = 0
    for contact, first, last in plan.stances():
        c = library.CONTACT_NAMES.index(contact)
        for j in (first, last):
            speed = np.abs(plan.velocities[j, c]).max()
            assert speed <= CONSTR_VIOL_TOL, (
                f"{contact} moves at {speed} m/s at t = {plan.trajectory.t[j]:.3f} s"
            )
            checked += 1
    assert checked >= 2 * len(library.CONTACT_NAMES)


def test_wheel_rolls_without_slipping(plan: Plan) -> None:
    c = library.CONTACT_NAMES.index(WHEEL)
    for j in range(plan.trajectory.n_knots):
        if WHEEL in plan.contacts(j):
            slip = np.abs(plan.velocities[j, c, :2]).max()
            assert slip <= CONSTR_VIOL_TOL, f"slip {slip} m/s at t = {plan.trajectory.t[j]:.3f} s"
