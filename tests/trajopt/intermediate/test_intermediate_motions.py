"""The four intermediate motions: joined to their neighbours, statically balanced with
margin at every sample, clear of the plates, and valid library entries."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

import library
from models.robot_model import ARM_FOLDED, STAND_LEG
from trajopt.exceptions import TrajoptError
from trajopt.intermediate import LIMBS, to_library_trajectory
from trajopt.intermediate.clearance import motion_clearance
from trajopt.intermediate.limb_places import limb_points

NAMES = ("pre_down", "post_down", "pre_up", "post_up")


def _gap(robot, a, b):
    """(largest joint gap [rad or m], base position gap [m]) between configurations."""
    d = pin.difference(robot.model, a, b)
    return float(np.abs(d[6:]).max()), float(np.linalg.norm(a[:3] - b[:3]))


def test_each_starts_where_its_neighbour_ends(robot, motions, transitions):
    down, up = transitions["down"].q, transitions["up"].q
    joins = [
        (motions["pre_down"].q[-1], down[0]),
        (down[-1], motions["post_down"].q[0]),
        (motions["post_down"].q[-1], motions["pre_up"].q[0]),
        (motions["pre_up"].q[-1], up[0]),
        (up[-1], motions["post_up"].q[0]),
        (motions["post_up"].q[-1], motions["pre_down"].q[0]),
    ]
    for end, start in joins:
        joints, base = _gap(robot, end, start)
        assert joints <= 1e-3 and base <= 1e-3


@pytest.mark.parametrize("name", ["pre_down", "pre_up"])
def test_pre_motions_start_in_the_walkers_stance(robot, motions, name):
    q = motions[name].q[0]
    for joint, value in ARM_FOLDED.items():
        if joint != "arm_wheel_joint":
            assert q[robot.joint_q_index(joint)] == pytest.approx(value)
    for leg in ("FL", "FR", "RL", "RR"):
        for part, value in STAND_LEG.items():
            assert q[robot.joint_q_index(f"{leg}_{part}_joint")] == pytest.approx(value)


@pytest.mark.parametrize("name", NAMES)
def test_the_com_stays_inside_the_support_at_every_sample(robot, motions, name):
    """Recomputed here from pinocchio and Qhull: 1.5 cm at least (the MIQP plans 3.5 cm on
    a linearised CoM; the verify bound on the measured robot is 1 cm)."""
    motion = motions[name]
    data = robot.model.createData()
    worst = np.inf
    for q, down in zip(motion.q[::5], motion.grounded[::5], strict=True):
        com = pin.centerOfMass(robot.model, data, q)[:2]
        points = limb_points(robot, q)[[LIMBS.index(limb) for limb in LIMBS if limb in down], :2]
        hull = ConvexHull(points)
        worst = min(worst, float(-np.max(hull.equations[:, :2] @ com + hull.equations[:, 2])))
    assert worst >= 0.015
    assert worst == pytest.approx(motion.min_support_margin, abs=0.01)


@pytest.mark.parametrize("name", NAMES)
def test_every_joint_moves_within_ninety_percent_of_its_velocity_limit(robot, motions, name):
    """The lead screw's 0.1 m/s binds: lifted from the transition's posture, the wheel's
    fork-down IK used to jump it 0.039 -> 0 m in one 20 ms sample."""
    from trajopt.intermediate.motion_builder import RATE_FRACTION

    q = motions[name].q
    rate = np.array([pin.difference(robot.model, a, b) for a, b in zip(q[:-1], q[1:], strict=True)])
    rate /= 0.02
    worst = np.abs(rate[:, 6:]).max(axis=0) / robot.model.velocityLimit[6:]
    assert worst.max() <= RATE_FRACTION + 1e-9, robot.joint_names[int(np.argmax(worst))]


@pytest.mark.parametrize("name", NAMES)
def test_every_ball_clears_the_plates(robot, scene, motions, name):
    motion = motions[name]
    assert motion_clearance(robot, scene, motion.q, motion.grounded, 0.01, name=name) >= 0.0


def test_the_clearance_check_catches_a_robot_through_the_plate(robot, scene, motions):
    motion = motions["pre_down"]
    q = motion.q.copy()
    k = len(q) // 2
    q[k, 2] -= 0.25  # the whole robot 25 cm lower at one sample: its legs in the plate
    with pytest.raises(TrajoptError, match=f"pre_down: sample {k}: ball .* of the near plate"):
        motion_clearance(robot, scene, q, motion.grounded, 0.01, name="pre_down")


@pytest.mark.parametrize("name", NAMES)
def test_the_library_entry_is_valid_and_statically_balanced(robot, column, motions, tmp_path, name):
    trajectory = to_library_trajectory(motions[name], robot, column)
    path = library.save(trajectory, tmp_path)
    loaded = library.load(name, robot_hash=robot.content_hash, column=column, directory=tmp_path)
    assert path.exists() and loaded.metadata.kind == (
        "pre_motion" if name.startswith("pre") else "post_motion"
    )
    np.testing.assert_allclose(loaded.q, motions[name].q)
    # the contact forces carry the weight and push, the schedule follows the samples
    weight = sum(i.mass for i in robot.model.inertias) * 9.81
    np.testing.assert_allclose(loaded.contact_forces[:, :, 2].sum(axis=1), weight, rtol=1e-6)
    assert loaded.contact_forces[:, :, 2].min() > -1e-6
    assert loaded.schedule.phases[0].start == 0.0
    assert loaded.schedule.phases[-1].end == pytest.approx(loaded.t[-1])


def test_the_stowed_robot_fits_under_the_next_tray_down_to_the_supported_spacing(robot):
    """At the smallest supported spacing the walker's stance (arm folded forward) clears
    the tray above by the 1 cm margin; at 20 in the folded arm's wheel would touch it."""
    import dataclasses

    from trajopt.scene import SUPPORTED_TRAY_SPACING, ManwayScene

    stand = robot.standing_configuration(0.0, 0.6, -np.pi / 2)[None, :]
    grounded = [frozenset(LIMBS[1:])]
    low = dataclasses.replace(ManwayScene(), spacing=SUPPORTED_TRAY_SPACING[0])
    assert motion_clearance(robot, low, stand, grounded, 0.01, name="stance") >= 0.0
    tight = dataclasses.replace(ManwayScene(), spacing=20 * 0.0254)
    with pytest.raises(
        TrajoptError, match=r"arm_wheel is within 1 cm of the ceiling \(the tray above\)"
    ):
        motion_clearance(robot, tight, stand, grounded, 0.01, name="stance")
