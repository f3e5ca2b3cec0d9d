"""The committed plans keep every ball and every body off every plate they do not stand on.

Each library trajectory, played through tray 0 of the default column, is checked twice:

* at the NLP's own collision check points, recomputed with pinocchio and numpy
  (:mod:`tests.trajopt.plate_clearance`): every collision ball, the feet's and the
  wheel's included, ``collision_margin`` clear of every plate solid, but a contact's balls
  from the solid its contact stands on where the NLP exempts them (at a knot where it is
  scheduled or in an approach phase, inside an interval where it is so at both ends); each
  row to IPOPT's ``constr_viol_tol``;
* every millisecond, sampled as the player samples it (:class:`library.TrajectorySampler`),
  in the MuJoCo scene: MuJoCo's collision detection checks the robot's collision
  primitives, at their real size, against the column's plates, and none may be more than
  ``PENETRATION_MAX`` inside one, but a foot sphere or the wheel against the plate its
  contact is scheduled on at that instant (a phase's closed interval: a contact touches
  down and lifts off at phase boundaries, at rest on its plate).

The contact schedule, and each contact's plate, is read from the file
(:mod:`tests.library.committed_plans`); an approach phase (:class:`trajopt.schedule.Phase`)
is a phase no longer than the longest approach of the pipeline's schedule, and the contact
it approaches is the one its neighbour has on a plate and it has not. A plan that fails
here cannot play: the controller would have to push a leg through steel.
"""

from __future__ import annotations

import math

import casadi as cs
import mujoco
import numpy as np
import pytest

import library
from models import RobotModel, default_column
from models.mujoco_scene import ROOT_JOINT, build_scene, plate_pieces
from models.robot_description import FOOT_FRAMES
from models.state_conversion import StateConversion
from tests.library.committed_plans import (
    CONSTR_VIOL_TOL,
    NAMES,
    TRAY,
    WHEEL,
    contacts_at,
    phase_plates,
    phases_at,
    tray_of,
)
from tests.trajopt.plate_clearance import check_point_clearances, check_points, interpolate
from trajopt.collocation import check_configuration
from trajopt.collocation import check_points as nlp_check_points
from trajopt.collocation_config import CollocationConfig
from trajopt.scene import YAW_TRANSITION_TO_MANWAY, ManwayScene
from trajopt.transitions import down_phases

# [m] deepest overlap allowed between a robot primitive and a plate it is not scheduled to
# touch. The NLP puts the wheel's contact point a radius below its axle; with the axle
# tilted by up to axle_tilt_max = 0.05 the cylinder's rim (half width 15 mm) reaches 0.75 mm
# lower, which the wheel shows 0.5 ms before it touches down.
PENETRATION_MAX = 0.001
STEP = 0.001  # [s] replay step, the player's control period
REPORTED_DISTANCE = 0.05  # [m] MuJoCo reports robot-plate pairs closer than this
# [s] a file's phase this short is an approach phase: the pipeline's approach phases last
# 25-40 ms (to IPOPT's tolerance: 1 ms is ample), its other phases at least 0.4 s
APPROACH_MAX = max(p.duration[1] for p in down_phases() if p.approach) + 1e-3
TRAJOPT_CONTACT = {WHEEL: "wheel"}  # library contact name -> trajopt's, where they differ
Pair = tuple[str, str | None, str, bool]  # robot geom, its contact, world geom, exempt


def approached_plates(
    trajectory: library.Trajectory, plates: tuple[dict[str, str], ...], time: float
) -> dict[str, str]:
    """``{contact: plate}`` of the contacts that an approach phase holding ``time`` [s]
    brings to their plate (the NLP exempts their balls from it there, as if touching)."""
    out: dict[str, str] = {}
    phases = trajectory.schedule.phases
    for p in phases_at(trajectory, time):
        if phases[p].end - phases[p].start > APPROACH_MAX:
            continue
        for q in (p - 1, p + 1):
            if 0 <= q < len(phases):
                out |= {c: plate for c, plate in plates[q].items() if c not in plates[p]}
    return out


def transform_world_to_transition(column) -> np.ndarray:
    """(4, 4) from the world to tray 0's transition frame (:mod:`trajopt.scene`)."""
    c, s = math.cos(YAW_TRANSITION_TO_MANWAY), math.sin(YAW_TRANSITION_TO_MANWAY)
    transition_to_manway = np.eye(4)
    transition_to_manway[:2, :2] = [[c, -s], [s, c]]
    return np.linalg.inv(column.transform_manway_to_world(TRAY) @ transition_to_manway)


@pytest.fixture(scope="module")
def mj_model() -> mujoco.MjModel:
    """The default column's MuJoCo scene, reporting robot-plate pairs closer than
    ``REPORTED_DISTANCE`` (the plates' collision margin; nothing is simulated)."""
    model = build_scene(default_column())
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 and model.geom_conaffinity[g]:
            model.geom_margin[g] = REPORTED_DISTANCE
    return model


def plate_overlaps(
    robot: RobotModel, model: mujoco.MjModel, name: str
) -> dict[Pair, tuple[float, float]]:
    """{(robot geom, its contact, world geom, exempt): (least distance [m], time [s])}.

    The robot geom's contact is ``None`` but for the foot spheres and the wheel; ``exempt``:
    the world geom is a piece of the plate that contact is scheduled on at that time. Only
    pairs closer than ``REPORTED_DISTANCE`` at some time of the replay appear.
    """
    column = default_column()
    trajectory = library.trajectory_in_world(library.load(name), column, TRAY)
    plates = phase_plates(trajectory)
    sampler = library.TrajectorySampler(trajectory)
    q, v, tau = sampler.buffers()
    data = mujoco.MjData(model)
    conversion = StateConversion.from_mujoco(robot, model, ROOT_JOINT)
    tray_of_geom = {
        model.geom(f"tray{tray.index}_plate{k}").id: tray.index
        for tray in column.trays
        for k in range(len(plate_pieces(column, tray.index)))
    }
    contact_of_geom = {model.geom(f"{foot}_geom").id: foot for foot in FOOT_FRAMES}
    wheel_body = model.body("arm_wheel").id
    contact_of_geom |= {g: WHEEL for g in range(model.ngeom) if model.geom_bodyid[g] == wheel_body}
    names = [model.geom(g).name for g in range(model.ngeom)]
    robot_body = model.geom_bodyid != 0
    worst: dict[Pair, tuple[float, float]] = {}
    times = np.append(
        np.arange(trajectory.start_time, trajectory.end_time, STEP), trajectory.end_time
    )
    for t in times:
        sampler.sample(t, q, v, tau)
        data.qpos[:] = conversion.q_to_qpos(q)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        scheduled = {
            (c, tray_of(plate)) for c, plate in contacts_at(trajectory, plates, float(t)).items()
        }
        pairs, distances = data.contact.geom[: data.ncon], data.contact.dist[: data.ncon]
        for (g1, g2), dist in zip(pairs.tolist(), distances.tolist(), strict=True):
            if robot_body[g1] == robot_body[g2]:
                continue
            robot_geom, world_geom = (g1, g2) if robot_body[g1] else (g2, g1)
            own = contact_of_geom.get(robot_geom)
            exempt = (own, tray_of_geom.get(world_geom)) in scheduled
            key = (names[robot_geom], own, names[world_geom], exempt)
            if key not in worst or dist < worst[key][0]:
                worst[key] = (dist, float(t - trajectory.start_time))
    return worst


def test_the_check_points_are_the_nlps() -> None:
    """The replay checks the configurations the NLP checks (CasADi's, on the file's knots)."""
    config = CollocationConfig()
    q = library.load("down").q
    points = check_points(len(q), config.collision_checks)
    assert points == nlp_check_points(len(q), config.collision_checks, static=False)
    Q = cs.DM(q.T)
    for j, k in points:
        expected = np.asarray(check_configuration(Q, j, k, config.collision_checks)).ravel()
        fraction = k / (config.collision_checks + 1)
        mine = q[j] if k == 0 else interpolate(q[j], q[j + 1], fraction)
        np.testing.assert_allclose(mine, expected, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_balls_clear_every_plate_at_the_nlps_check_points(robot: RobotModel, name: str) -> None:
    column, config = default_column(), CollocationConfig()
    scene = ManwayScene.from_column(column)
    scene.check_column(column, TRAY)  # the lower plate is solid where the robot lands
    trajectory = library.trajectory_in_world(library.load(name), column, TRAY)
    plates = phase_plates(trajectory)
    touching = [
        {
            (TRAJOPT_CONTACT.get(c, c), plate)
            for c, plate in (
                contacts_at(trajectory, plates, t) | approached_plates(trajectory, plates, t)
            ).items()
        }
        for t in trajectory.t
    ]
    found = check_point_clearances(
        robot,
        trajectory.q,
        trajectory.t,
        touching,
        scene,
        config.collision_margin,
        config.collision_checks,
        config.far_wall_height,
        transform_world_to_transition(column),
    )
    assert {c.ball for c in found} >= {*FOOT_FRAMES, "arm_wheel"}  # feet and wheel checked
    bad = [c for c in found if c.row < -CONSTR_VIOL_TOL]
    assert not bad, f"{name}: " + "; ".join(str(c) for c in bad[:5])


@pytest.mark.parametrize("name", NAMES)
def test_plan_keeps_every_body_out_of_the_plates(
    robot: RobotModel, mj_model: mujoco.MjModel, name: str
) -> None:
    overlaps = plate_overlaps(robot, mj_model, name)
    checked = sorted(
        (dist, t, geom, plate)
        for (geom, _, plate, exempt), (dist, t) in overlaps.items()
        if not exempt
    )
    # each foot and the wheel came close to a plate it was not scheduled on, and was checked
    assert {own for (_, own, _, exempt) in overlaps if not exempt} >= {*FOOT_FRAMES, WHEEL}
    bad = [c for c in checked if -c[0] > PENETRATION_MAX]
    assert not bad, f"{name}: " + "; ".join(
        f"{geom} {-dist * 1e3:.2f} mm inside {plate} at t = {t:.3f} s"
        for dist, t, geom, plate in bad[:5]
    )
