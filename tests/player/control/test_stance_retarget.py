"""Stance-leg retargeting: the planned base over the feet where they are measured."""

import numpy as np
import pinocchio as pin
import pytest

from models.robot_description import FOOT_RADIUS
from player.control.exceptions import ControlError
from player.control.stance_retarget import RetargetConfig, StanceRetarget

FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")
ALL_STANCE = np.ones(5, dtype=bool)


def feet_in_world(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([data.oMf[robot.frame_id(f)].translation for f in FEET])


def moved(q, shift, yaw):
    """q with its base moved by ``shift`` [m] and turned by ``yaw`` [rad] about world z, the
    joints unchanged (so the feet move with it)."""
    out = q.copy()
    out[:3] += shift
    turn = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw))
    out[3:7] = (turn * pin.Quaternion(q[3:7])).coeffs()
    return out


@pytest.fixture
def planned(robot):
    return robot.standing_configuration()


def test_no_offset_no_correction(robot, planned):
    retarget = StanceRetarget(robot)
    q_d = planned.copy()
    for _ in range(500):
        retarget.apply(planned, q_d, ALL_STANCE, 0.001)
    np.testing.assert_allclose(q_d, planned, atol=1e-9)
    np.testing.assert_allclose(retarget.offsets, 0.0, atol=1e-12)


def test_full_weight_puts_planned_base_over_measured_feet(robot, planned):
    """After ``blend`` the stance legs' references, under the planned base, reach the feet
    where the measured (offset) robot has them: 2 cm, 1.5 cm and 5 deg off."""
    config = RetargetConfig(blend=0.1)
    retarget = StanceRetarget(robot, config)
    measured = moved(planned, np.array([0.02, -0.015, 0.0]), np.deg2rad(5.0))
    for _ in range(100):
        q_d = planned.copy()
        retarget.apply(measured, q_d, ALL_STANCE, 0.001)
    np.testing.assert_allclose(retarget.weights, 1.0)
    np.testing.assert_allclose(q_d[:7], planned[:7])  # the base stays the plan's
    np.testing.assert_allclose(feet_in_world(robot, q_d), feet_in_world(robot, measured), atol=1e-9)
    assert np.all(retarget.offsets > 0.005)


def test_correction_fades_in_and_out(robot, planned):
    config = RetargetConfig(blend=0.1, swing=False)  # the swing leg plays the plan
    retarget = StanceRetarget(robot, config)
    measured = moved(planned, np.array([0.01, 0.0, 0.0]), 0.0)
    fl = robot.joint_q_index("FL_thigh_joint")
    changes = []
    for tick in range(300):
        stance = ALL_STANCE.copy()
        stance[0] = tick < 150  # FL lifts off at tick 150
        q_d = planned.copy()
        retarget.apply(measured, q_d, stance, 0.001)
        changes.append(q_d[fl] - planned[fl])
    changes = np.abs(changes)
    full = changes[120]
    assert full > 1e-3
    np.testing.assert_allclose(changes[49], 0.5 * full, rtol=1e-6)  # half way in
    np.testing.assert_allclose(changes[199], 0.5 * full, rtol=1e-6)  # half way out
    assert changes[260] == 0.0
    assert np.all(np.diff(changes[:100]) > 0.0)


def test_swing_leg_keeps_the_plan_without_swing_tracking(robot, planned):
    retarget = StanceRetarget(robot, RetargetConfig(swing=False))
    measured = moved(planned, np.array([0.01, 0.01, 0.0]), 0.0)
    stance = np.array([True, True, True, False, False])
    q_d = planned.copy()
    for _ in range(400):
        q_d = planned.copy()
        retarget.apply(measured, q_d, stance, 0.001)
    rr = robot.joint_q_index("RR_hip_joint")
    np.testing.assert_array_equal(q_d[rr : rr + 3], planned[rr : rr + 3])
    assert retarget.offsets[3] == 0.0


def test_a_foot_far_from_its_plan_is_a_control_error(robot, planned):
    retarget = StanceRetarget(robot, RetargetConfig(max_correction=0.05))
    measured = moved(planned, np.array([0.06, 0.0, 0.0]), 0.0)
    with pytest.raises(ControlError, match="stance foot FL starts 0.060 m from its planned place"):
        retarget.apply(measured, planned.copy(), ALL_STANCE, 0.001)


@pytest.mark.parametrize("field, value", [("blend", 0.0), ("max_correction", -1.0)])
def test_bad_config(field, value):
    with pytest.raises(ValueError, match=field):
        RetargetConfig(**{field: value})


def test_a_stance_foot_is_followed_as_its_ball_rolls(robot, planned):
    """The plan turns the calves by pitching the base 0.1 rad about world y with the joints
    unchanged: each ball rolls r * 0.1 along +x, and the legs reach for it there."""
    retarget = StanceRetarget(robot, RetargetConfig(blend=0.001, rate_max=1e9))
    retarget.apply(planned, planned.copy(), ALL_STANCE, 0.001)  # latched, no offset
    pitched = planned.copy()
    pitched[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.1, 0.0)).coeffs()
    q_d = pitched.copy()
    retarget.apply(pitched, q_d, ALL_STANCE, 0.001)
    expected = feet_in_world(robot, pitched) + np.array([FOOT_RADIUS * 0.1, 0.0, 0.0])
    np.testing.assert_allclose(feet_in_world(robot, q_d), expected, atol=1e-9)
    q_d = pitched.copy()
    StanceRetarget(robot, RetargetConfig(blend=0.001, rate_max=1e9, rolling=False)).apply(
        pitched, q_d, ALL_STANCE, 0.001
    )
    np.testing.assert_allclose(feet_in_world(robot, q_d), feet_in_world(robot, pitched), atol=1e-9)


def test_a_swing_foot_keeps_its_planned_height_from_the_measured_base(robot, planned):
    """The measured base sags 2 cm and pitches 0.05 rad: the swing leg's reference brings
    the foot back near its planned height in the world (one damped least-squares step
    from the plan's joints), from where the base really is."""
    retarget = StanceRetarget(robot, RetargetConfig(blend=0.001, rate_max=1e9))
    measured = planned.copy()
    measured[2] -= 0.02
    measured[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.05, 0.0)).coeffs()
    stance = np.array([True, True, True, False, False])
    q_d = planned.copy()
    retarget.apply(measured, q_d, stance, 0.001)
    reached = measured.copy()
    rr = robot.joint_q_index("RR_hip_joint")
    reached[rr : rr + 3] = q_d[rr : rr + 3]
    goal = feet_in_world(robot, planned)[3, 2]
    before = abs(feet_in_world(robot, measured)[3, 2] - goal)
    after = abs(feet_in_world(robot, reached)[3, 2] - goal)
    assert before > 0.01 and after < 0.2 * before


def wheel_in_world(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id("wheel_contact")].translation.copy()


def test_the_wheel_is_kept_where_it_stood_across_the_arm(robot, planned):
    """The measured arm is turned 0.03 rad from the plan, the wheel on its plate: the arm
    yaw's reference turns with it, so the wheel is not dragged along its axle; with the
    wheel off its plate the plan's yaw is played."""
    yaw = robot.joint_q_index("arm_yaw_joint")
    measured = planned.copy()
    measured[yaw] += 0.03
    retarget = StanceRetarget(robot, RetargetConfig(blend=0.001, rate_max=1e9))
    q_d = planned.copy()
    retarget.apply(measured, q_d, ALL_STANCE, 0.001)
    assert q_d[yaw] - planned[yaw] == pytest.approx(0.03, rel=0.05)
    moved = np.linalg.norm(wheel_in_world(robot, q_d)[:2] - wheel_in_world(robot, measured)[:2])
    before = np.linalg.norm(
        wheel_in_world(robot, planned)[:2] - wheel_in_world(robot, measured)[:2]
    )
    assert moved < 0.1 * before
    free = ALL_STANCE.copy()
    free[4] = False
    for _ in range(3):
        q_d = planned.copy()
        retarget.apply(measured, q_d, free, 0.001)
    assert q_d[yaw] == pytest.approx(planned[yaw], abs=1e-12)


def test_a_free_wheel_keeps_its_planned_height_from_the_measured_base(robot, planned):
    """The measured base sags 1 cm and pitches 3 deg, the wheel off its plate: the arm
    pitch's reference brings the wheel back near its planned height in the world; once the
    wheel is on its plate the correction fades out (the plan's pitch is played)."""
    pitch = robot.joint_q_index("arm_pitch_joint")
    retarget = StanceRetarget(robot, RetargetConfig(blend=0.001, rate_max=1e9))
    measured = planned.copy()
    measured[2] -= 0.01
    measured[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, np.deg2rad(3.0), 0.0)).coeffs()
    free = ALL_STANCE.copy()
    free[4] = False
    q_d = planned.copy()
    retarget.apply(measured, q_d, free, 0.001)
    reached = measured.copy()
    reached[pitch] = q_d[pitch]
    goal = wheel_in_world(robot, planned)[2]
    before = abs(wheel_in_world(robot, measured)[2] - goal)
    after = abs(wheel_in_world(robot, reached)[2] - goal)
    assert before > 0.01 and after < 0.1 * before
    for _ in range(3):
        q_d = planned.copy()
        retarget.apply(measured, q_d, ALL_STANCE, 0.001)
    assert q_d[pitch] == pytest.approx(planned[pitch], abs=1e-12)
    off = StanceRetarget(robot, RetargetConfig(blend=0.001, rate_max=1e9, wheel_swing=False))
    q_d = planned.copy()
    off.apply(measured, q_d, free, 0.001)
    assert q_d[pitch] == planned[pitch]


def test_no_correction_changes_faster_than_its_rate_limit(robot, planned):
    config = RetargetConfig(blend=0.001, rate_max=2.0)
    retarget = StanceRetarget(robot, config)
    measured = moved(planned, np.array([0.02, 0.0, 0.0]), 0.0)
    previous = planned.copy()
    steps = []
    for _ in range(200):
        q_d = planned.copy()
        retarget.apply(measured, q_d, ALL_STANCE, 0.001)
        steps.append(np.abs(q_d[7:19] - previous[7:19]).max())
        previous = q_d
    assert max(steps) <= 2.0 * 0.001 + 1e-12
    assert steps[-1] < 1e-9  # it got there
