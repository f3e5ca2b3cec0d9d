"""The pieces of the collocation NLP, checked against pinocchio and finite differences."""

from __future__ import annotations

import dataclasses

import casadi as cs
import numpy as np
import pinocchio as pin
import pytest

from models import INCH, RobotModel, default_column
from models.robot_description import FOOT_FRAMES, FOOT_RADIUS, WHEEL_RADIUS
from trajopt.collision_spheres import COLLISION_SPHERES
from trajopt.exceptions import ScheduleError, TrajoptError
from trajopt.guess import constant_guess
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.scene import (
    PLATE_SOLIDS,
    ManwayScene,
    squared_distance_to_box,
    upper_plate_boxes,
)
from trajopt.schedule import Phase

RNG = np.random.default_rng(3)
N_STATES = 10


def random_state(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
    q[robot.joint_q_index("arm_wheel_joint")] = RNG.uniform(-3, 3)
    return q, RNG.normal(size=robot.nv)


def contact_jacobians(robot: RobotModel, q: np.ndarray) -> list[np.ndarray]:
    """J_c (3, nv) of the five contact points, from pinocchio."""
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    skew_ez = pin.skew(np.array([0.0, 0.0, 1.0]))
    out = []
    for frame, radius in [(f, FOOT_RADIUS) for f in FOOT_FRAMES] + [("arm_wheel", WHEEL_RADIUS)]:
        J = pin.getFrameJacobian(robot.model, data, robot.frame_id(frame), pin.LOCAL_WORLD_ALIGNED)
        out.append(J[:3] + radius * skew_ez @ J[3:])
    return out


def test_dynamics_residual_matches_pinocchio(robot: RobotModel, knots: KnotFunctions) -> None:
    data = robot.model.createData()
    for _ in range(N_STATES):
        q, v = random_state(robot)
        a = RNG.normal(size=robot.nv)
        tau = RNG.normal(size=knots.na) * 5
        f = RNG.normal(size=(3, len(CONTACTS))) * 20
        expected = pin.rnea(robot.model, data, q, v, a) - robot.selection.T @ tau
        for c, Jc in enumerate(contact_jacobians(robot, q)):
            expected -= Jc.T @ f[:, c]
        got = np.asarray(knots.dynamics_residual(q, v, a, tau, f)).ravel()
        np.testing.assert_allclose(got, expected, atol=1e-8)


def test_contact_velocity_is_material_point_derivative(
    robot: RobotModel, knots: KnotFunctions
) -> None:
    """Pdot equals the finite difference of the contact point carried by its body."""
    eps = 1e-6
    data = robot.model.createData()
    frames = [*FOOT_FRAMES, "arm_wheel"]
    for _ in range(N_STATES):
        q, v = random_state(robot)
        P, Pdot = (np.asarray(x) for x in knots.contact_points(q, v))
        q1 = pin.integrate(robot.model, q, eps * v)
        for c, frame in enumerate(frames):
            pin.framesForwardKinematics(robot.model, data, q)
            before = data.oMf[robot.frame_id(frame)].copy()
            offset_in_body = before.rotation.T @ (P[:, c] - before.translation)
            pin.framesForwardKinematics(robot.model, data, q1)
            moved = data.oMf[robot.frame_id(frame)].act(offset_in_body)
            np.testing.assert_allclose((moved - P[:, c]) / eps, Pdot[:, c], atol=1e-4)


WALL = 0.4  # [m] a far wall for the test


def test_collision_clearances_match_numpy(robot: RobotModel, knots: KnotFunctions) -> None:
    scene = ManwayScene()
    data = robot.model.createData()

    boxes = [
        (np.asarray(c).ravel(), np.asarray(h).ravel())
        for c, h in upper_plate_boxes(cs.DM(scene.as_vector()), WALL)
    ]
    far_top = boxes[PLATE_SOLIDS.index("far")][0][2] + boxes[PLATE_SOLIDS.index("far")][1][2]
    assert far_top == pytest.approx(WALL)
    margin = 0.01
    for _ in range(3):
        q, _ = random_state(robot)
        got = np.asarray(knots.collision(q, scene.as_vector(), margin, WALL))
        pin.framesForwardKinematics(robot.model, data, q)
        for i, sphere in enumerate(COLLISION_SPHERES):
            centre = data.oMf[robot.frame_id(sphere.frame)].act(np.array(sphere.offset))
            clear = sphere.radius + margin
            for b, (c, h) in enumerate(boxes):
                excess = np.maximum(np.abs(centre - c) - h, 0.0)
                assert got[i, b] == pytest.approx(excess @ excess - clear**2, abs=1e-12)
            assert got[i, 4] == pytest.approx(centre[2] + scene.spacing - clear, abs=1e-12)


def test_box_distance_is_zero_inside_and_euclidean_outside() -> None:
    centre, half = cs.DM([0.0, 0.0, 0.0]), cs.DM([1.0, 2.0, 0.5])
    assert float(squared_distance_to_box(cs.DM([0.5, -1.0, 0.2]), centre, half)) == 0.0
    assert float(squared_distance_to_box(cs.DM([4.0, 6.0, 0.5]), centre, half)) == pytest.approx(
        9.0 + 16.0
    )


def test_default_column_landing_region_is_solid() -> None:
    ManwayScene.from_column(default_column()).check_column(default_column(), 0)


def test_lower_manway_in_landing_region_is_refused() -> None:
    column = default_column()
    trays = list(column.trays)
    trays[1] = dataclasses.replace(trays[1], manway=trays[0].manway)  # right below the upper one
    bad = dataclasses.replace(column, trays=tuple(trays))
    with pytest.raises(TrajoptError, match="tray 1"):
        ManwayScene.from_column(bad).check_column(bad, 0)


def test_landing_region_beyond_the_lower_tray_is_refused() -> None:
    small = dataclasses.replace(default_column(), tray_radius=0.75)  # 0.889 m by default
    with pytest.raises(TrajoptError, match=r"corner .* lies outside tray 1 \(radius 0.750 m\)"):
        ManwayScene.from_column(small).check_column(small, 0)


@pytest.mark.parametrize("inches", [20.0, 27.0])
def test_a_tray_spacing_outside_the_supported_range_is_refused(inches: float) -> None:
    column = dataclasses.replace(default_column(), tray_spacing=inches * INCH)
    with pytest.raises(TrajoptError, match=rf"spacing {inches:.1f} in .* supported range 22-26 in"):
        ManwayScene.from_column(column).check_column(column, 0)


@pytest.mark.parametrize("inches", [22.0, 26.0])
def test_the_ends_of_the_supported_range_are_accepted(inches: float) -> None:
    column = dataclasses.replace(default_column(), tray_spacing=inches * INCH)
    ManwayScene.from_column(column).check_column(column, 0)


def test_phase_validation_names_the_problem() -> None:
    with pytest.raises(ScheduleError, match="unknown foot"):
        Phase("p", {"XX_foot": "upper"}, True)
    with pytest.raises(ScheduleError, match="support polygon"):
        Phase("p", {"FL_foot": "upper"}, True)
    with pytest.raises(ScheduleError, match="unknown plate"):
        Phase("p", {f: "middle" for f in FOOT_FRAMES})


def test_polygon_order_is_counter_clockwise(knots: KnotFunctions, robot: RobotModel) -> None:
    q = robot.standing_configuration()
    q[robot.joint_q_index("arm_pitch_joint")] = 0.0  # boom ahead: the wheel ahead of the feet
    q[robot.joint_q_index("arm_wrist_joint")] = 0.0
    P = knots.contact_points_numeric(q)
    phase = Phase("all", {f: "upper" for f in FOOT_FRAMES}, True)
    corners = np.array([P[:2, CONTACTS.index(c)] for c in phase.polygon])
    x, y = corners[:, 0], corners[:, 1]
    signed_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert signed_area > 0.0


def test_a_contact_ball_is_exempt_only_from_the_plate_it_touches() -> None:
    from trajopt.collision_spheres import sphere_index
    from trajopt.collocation import _checked_entries

    n, solids = len(COLLISION_SPHERES), len(PLATE_SOLIDS)
    everything = set(range(n * solids))
    assert set(_checked_entries(set())) == everything
    touching = {("wheel", "lower"), ("FL_foot", "upper"), ("RR_foot", "lower")}
    free = everything - set(_checked_entries(touching))
    expected = {
        PLATE_SOLIDS.index("lower") * n + sphere_index("arm_wheel"),
        PLATE_SOLIDS.index("near") * n + sphere_index("FL_foot"),
        PLATE_SOLIDS.index("near") * n + sphere_index("FL_calf_3"),
        PLATE_SOLIDS.index("lower") * n + sphere_index("RR_foot"),
        PLATE_SOLIDS.index("lower") * n + sphere_index("RR_calf_3"),
    }
    assert free == expected


def test_the_force_scale_is_the_weight_under_the_models_gravity() -> None:
    """Gravity has one home, the robot model: the NLP's force scale and the constant
    guess's contact forces follow it."""
    moon = RobotModel()
    moon.model.gravity = pin.Motion(np.array([0.0, 0.0, -1.62]), np.zeros(3))  # [m/s^2]
    knots = KnotFunctions(moon)
    mass = pin.computeTotalMass(moon.model)
    assert knots.gravity == pytest.approx(1.62, abs=1e-15)
    assert knots.weight == pytest.approx(mass * 1.62, rel=1e-12)
    phase = Phase("stand", {f: "upper" for f in FOOT_FRAMES}, n_intervals=2)
    guess = constant_guess(knots, (phase,), moon.standing_configuration())
    np.testing.assert_allclose(guess.forces[0][:, :, 2].sum(axis=1), mass * 1.62, rtol=1e-12)
    q = moon.standing_configuration()
    residual = knots.dynamics_residual(q, np.zeros(moon.nv), np.zeros(moon.nv), 0, 0)
    np.testing.assert_allclose(np.asarray(residual).ravel()[2], knots.weight, rtol=1e-9)


def test_the_approach_phase_is_found_from_its_neighbours_both_ways() -> None:
    """*down*'s approach brings the wheel to the lower plate, its first knot the far one;
    *up* (the schedule reversed) has the same phase as the wheel's departure, its last knot
    the far one; no other phase approaches anything."""
    from trajopt.schedule import approached_contacts, reversed_schedule
    from trajopt.transitions import down_phases

    down = down_phases()
    up = reversed_schedule(down)
    a = next(p for p, phase in enumerate(down) if phase.approach)
    assert down[a - 1].name == "reach" and down[a + 1].name == "load_wheel"
    assert approached_contacts(down, a) == [("wheel", "lower", 0)]
    b = len(up) - 1 - a
    assert approached_contacts(up, b) == [("wheel", "lower", up[b].n_intervals)]
    others = [p for p in range(len(down)) if p != a]
    assert all(approached_contacts(down, p) == [] for p in others)


def test_swing_lift_applies_one_knot_beyond_the_approach_phase() -> None:
    """The wheel is ``swing_lift`` above the plate one knot before the approach starts
    (after the departure ends), never at the approach's own knots, whose far one has it
    at ``approach_height``; the clearance rows exempt the wheel there and inside the
    approach interval, not one knot farther out."""
    from trajopt.collocation import _knot_contacts, _swinging_near_plate
    from trajopt.schedule import reversed_schedule
    from trajopt.transitions import coarse, down_phases

    for phases in (down_phases(), reversed_schedule(down_phases()), coarse(down_phases(), 0.75)):
        a = next(p for p, phase in enumerate(phases) if phase.approach)
        assert phases[a].n_intervals == 1
        lifts = {
            (p, k): _swinging_near_plate(phases, p, k)
            for p in range(len(phases))
            for k in range(phases[p].n_intervals + 1)
        }
        wheel = sorted(key for key, pairs in lifts.items() if ("wheel", "lower") in pairs)
        start = sum(p.n_intervals for p in phases[:a])  # the approach's first knot
        landing = phases[a + 1].wheel  # down: the wheel lands after the approach
        neighbour = a - 1 if landing else a + 1
        k = phases[neighbour].n_intervals - 1 if landing else 1
        assert wheel == [(neighbour, k)]
        exempt = [j for j, t in enumerate(_knot_contacts(phases)) if ("wheel", "lower") in t]
        if landing:
            assert exempt[0] == start
        else:
            assert exempt[-1] == start + 1


def test_resampling_the_keyframes_inserts_the_approach_phase(knots: KnotFunctions) -> None:
    """The keyframes have no approach phase; resampled to the collocation schedule, it is
    held at the knot it is inserted at, with the feet's forces of the phase before it."""
    from trajopt.guess import resample
    from trajopt.pipeline import keyframe_phases
    from trajopt.transitions import coarse, down_phases

    target = coarse(down_phases(), 0.75)
    source_phases = keyframe_phases(target)
    assert len(source_phases) == len(target) - 1
    n_src = sum(p.n_intervals for p in source_phases) + 1
    q = np.tile(RobotModel().standing_configuration(), (n_src, 1))
    q[:, 0] = np.linspace(0.0, 1.0, n_src)
    source = constant_guess(knots, source_phases, q[0])
    source = dataclasses.replace(source, q=q)
    guess = resample(knots, source_phases, source, target, has_velocity=False)
    assert guess.q.shape[0] == sum(p.n_intervals for p in target) + 1
    assert len(guess.durations) == len(guess.forces) == len(target)
    a = next(p for p, phase in enumerate(target) if phase.approach)
    first = sum(p.n_intervals for p in target[:a])
    np.testing.assert_allclose(guess.q[first + 1], guess.q[first])
    assert guess.q[first, 0] == pytest.approx(q[source_phases[0].n_intervals, 0])
    assert guess.durations[a] == pytest.approx(np.mean(target[a].duration))
    wheel = CONTACTS.index("wheel")
    assert np.all(guess.forces[a][:, wheel] == 0.0)
    np.testing.assert_allclose(guess.forces[a][0], guess.forces[a - 1][-1])
