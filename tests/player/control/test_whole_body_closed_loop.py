"""Closed loop in MuJoCo on the top tray: IK + QP + impedance sway the body and lift a foot."""

import numpy as np
import pinocchio as pin
import pytest

from models.column import default_column
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.control.contact_dynamics import ContactDynamics
from player.control.exceptions import InfeasibleQPError
from player.control.inverse_dynamics_qp import InverseDynamicsConfig
from player.control.reference import WholeBodyReference
from player.control.whole_body_controller import WholeBodyController, WholeBodyControllerConfig

SETTLE = 0.3  # [s] holding the initial pose before moving


def smooth_step(t: float, duration: float) -> tuple[float, float, float]:
    """Quintic 0 -> 1 over ``duration`` [s]: value, rate [1/s], second rate [1/s^2]."""
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0, 0.0
    x = t / duration
    return (
        10 * x**3 - 15 * x**4 + 6 * x**5,
        (30 * x**2 - 60 * x**3 + 30 * x**4) / duration,
        (60 * x - 180 * x**2 + 120 * x**3) / duration**2,
    )


def roll_pitch(quat_xyzw: np.ndarray) -> tuple[float, float]:
    rpy = pin.rpy.matrixToRpy(pin.Quaternion(quat_xyzw).toRotationMatrix())
    return float(rpy[0]), float(rpy[1])


@pytest.fixture(scope="module")
def backend():
    return MujocoBackend(default_column(), RobotModel())


def level_rotation(quat_xyzw: np.ndarray) -> np.ndarray:
    """The base's yaw alone, as a rotation (3, 3)."""
    yaw = pin.rpy.matrixToRpy(pin.Quaternion(quat_xyzw).toRotationMatrix())[2]
    return pin.utils.rpyToMatrix(0.0, 0.0, yaw)


@pytest.fixture()
def setup(backend):
    robot = backend.robot
    state = backend.reset().true_state
    controller = WholeBodyController(robot, backend.column.friction, backend.dt)
    controller.reset(state)
    terms = ContactDynamics(robot)
    terms.update(state.q, state.v)
    return robot, backend, controller, terms, state


def run(backend, controller, terms, state, reference_at, duration, on_tick=None):
    """Drive the robot for ``duration`` [s]; returns the worst base error [m] and torque ratio."""
    robot = controller.robot
    worst_error, worst_ratio = 0.0, 0.0
    for k in range(int(round(duration / backend.dt))):
        reference = reference_at(k * backend.dt)
        command = controller.compute(state, reference)
        assert np.all(np.abs(controller.solution.tau) <= robot.tau_max + 1e-6)
        worst_ratio = max(worst_ratio, controller.torque_ratio)  # before the drivers' clip
        state = backend.step(command).true_state
        terms.update(state.q, state.v)
        worst_error = max(
            worst_error, float(np.linalg.norm(state.q[:3] - reference.position_base_in_world))
        )
        if on_tick is not None:
            on_tick(k * backend.dt, state, reference)
    return state, worst_error, worst_ratio


def test_sways_sideways_and_down_on_four_feet(setup):
    robot, backend, controller, terms, state = setup
    feet = terms.position_feet_in_world.copy()
    start = state.q[:3].copy()
    level = level_rotation(state.q[3:7])
    sway = np.array([0.0, 0.03, -0.03])  # [m] sideways and down at the middle of the motion
    period = 2.0  # [s] out and back

    def reference_at(t):
        s, ds, dds = 0.0, 0.0, 0.0
        if t > SETTLE:
            w = 2 * np.pi / period
            phase = w * min(t - SETTLE, period)
            s, ds, dds = (1 - np.cos(phase)) / 2, w * np.sin(phase) / 2, w * w * np.cos(phase) / 2
        return WholeBodyReference(
            position_base_in_world=start + sway * s,
            rotation_base_to_world=level,
            stance=np.ones(4, dtype=bool),
            position_feet_in_world=feet,
            velocity_base_in_world=sway * ds,
            acceleration_base_in_world=sway * dds,
        )

    reached = []
    state, worst_error, worst_ratio = run(
        backend,
        controller,
        terms,
        state,
        reference_at,
        SETTLE + period,
        on_tick=lambda t, s, r: reached.append(s.q[:3] - start),
    )
    reached = np.array(reached)
    assert worst_error < 0.01, f"base strayed {worst_error:.4f} m from its reference"
    assert worst_ratio < 1.0, "a motor saturated"
    assert reached[:, 1].max() > 0.025 and reached[:, 2].min() < -0.025, "the body did not sway"
    slip = np.linalg.norm(terms.position_feet_in_world - feet, axis=1).max()
    assert slip < 0.005, f"a stance foot slid {slip:.4f} m"


def test_lifts_a_foot_on_a_three_foot_stance(setup):
    robot, backend, controller, terms, state = setup
    feet0 = terms.position_feet_in_world.copy()
    start = state.q[:3].copy()
    level = level_rotation(state.q[3:7])
    swing = 0  # FL; support triangle FR, RL, RR
    # [m] body shifted so that the CoM comes 4/5 of the way to the support triangle's
    # centroid (FR, RL, RR): the arm carried forward puts the CoM 3 cm ahead of the base
    com = pin.centerOfMass(robot.model, robot.model.createData(), state.q)[:2]
    centroid = terms.position_feet_in_world[1:, :2].mean(axis=0)
    shift = np.append(0.8 * (centroid - com), 0.0)
    lift = np.array([0.0, 0.0, 0.05])  # [m]
    schedule = {
        "shift": (SETTLE, 1.0),
        "up": (SETTLE + 1.3, 0.5),
        "down": (SETTLE + 2.0, 0.5),
        "land": (SETTLE + 2.5, 0.2),
        "back": (SETTLE + 2.7, 1.0),
    }
    duration = SETTLE + 3.7

    def step_of(name, t):
        begin, length = schedule[name]
        return np.array(smooth_step(t - begin, length))

    def reference_at(t):
        base = step_of("shift", t) - step_of("back", t)
        foot = step_of("up", t) - step_of("down", t)
        feet = feet0.copy()
        velocity_feet, acceleration_feet = np.zeros((4, 3)), np.zeros((4, 3))
        feet[swing] += lift * foot[0]
        velocity_feet[swing], acceleration_feet[swing] = lift * foot[1], lift * foot[2]
        stance = np.ones(4, dtype=bool)
        stance[swing] = not schedule["up"][0] <= t < schedule["land"][0]
        return WholeBodyReference(
            position_base_in_world=start + shift * base[0],
            rotation_base_to_world=level,
            stance=stance,
            position_feet_in_world=feet,
            velocity_feet_in_world=velocity_feet,
            acceleration_feet_in_world=acceleration_feet,
            velocity_base_in_world=shift * base[1],
            acceleration_base_in_world=shift * base[2],
        )

    data = robot.model.createData()
    record = {"com_margin": np.inf, "top": -np.inf, "tilt": 0.0}

    def on_tick(t, state, reference):
        if not reference.stance[swing]:
            com = pin.centerOfMass(robot.model, data, state.q)[:2]
            support = terms.position_feet_in_world[[1, 3, 2], :2]  # FR, RR, RL: clockwise
            for a, b in zip(support, np.roll(support, -1, axis=0), strict=True):
                edge = b - a
                inward = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
                record["com_margin"] = min(record["com_margin"], float(inward @ (com - a)))
            height = terms.position_feet_in_world[swing, 2] - feet0[swing, 2]
            record["top"] = max(record["top"], float(height))
        record["tilt"] = max(record["tilt"], *map(abs, roll_pitch(state.q[3:7])))

    state, worst_error, worst_ratio = run(
        backend, controller, terms, state, reference_at, duration, on_tick
    )
    assert record["com_margin"] > 0.03, "CoM not well inside the support triangle"
    assert record["top"] > 0.045, f"foot only lifted {record['top']:.3f} m"
    assert record["tilt"] < 0.1, "body tilted: fall"
    assert worst_error < 0.01, f"base strayed {worst_error:.4f} m from its reference"
    assert worst_ratio < 1.0, "a motor saturated"
    np.testing.assert_allclose(terms.position_feet_in_world, feet0, atol=0.01)


def test_an_infeasible_tick_raises_instead_of_returning_torques(backend):
    """Demanding 400 N on every foot exceeds the motors: compute raises, carrying the QP."""
    robot = backend.robot
    state = backend.reset().true_state
    config = WholeBodyControllerConfig(
        qp=InverseDynamicsConfig(force_normal_min=400.0, force_normal_max=500.0)
    )
    controller = WholeBodyController(robot, backend.column.friction, backend.dt, config)
    terms = ContactDynamics(robot)
    terms.update(state.q, state.v)
    reference = WholeBodyReference(
        position_base_in_world=state.q[:3],
        rotation_base_to_world=level_rotation(state.q[3:7]),
        stance=np.ones(4, dtype=bool),
        position_feet_in_world=terms.position_feet_in_world.copy(),
    )
    with pytest.raises(InfeasibleQPError) as caught:
        controller.compute(state, reference)
    assert caught.value.problem.stance.all()
