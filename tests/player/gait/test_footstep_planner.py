"""Footstep planner: sequence, Raibert targets, safety of every target, body shift."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel
from models.column import default_column
from models.robot_description import FOOT_RADIUS, LEG_NAMES
from player.gait import (
    SWING_ORDER,
    FootholdRegion,
    FootstepPlanner,
    FootstepPlannerConfig,
    GaitError,
    GaitSequence,
    LegGeometry,
    LegReach,
)
from tests.player.gait.robot_edits import stretched_robot

_COLUMN = default_column()


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def _standing(robot: RobotModel, x: float, y: float, yaw: float):
    """(feet (4, 3), base (3,)) of the nominal stance on tray 0 at (x, y, yaw)."""
    q = robot.standing_configuration(x, y, yaw, _COLUMN.trays[0].height)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    feet = np.array([data.oMf[robot.frame_id(f)].translation for f in robot.foot_frames])
    return feet, q[:3].copy()


def test_swing_order_is_the_papers() -> None:
    assert SWING_ORDER == ("FL", "RR", "FR", "RL")  # FL -> BR -> FR -> BL
    sequence = GaitSequence()
    assert [sequence.advance() for _ in range(9)] == [*SWING_ORDER, *SWING_ORDER, "FL"]
    assert sequence.leg_after("RL") == "FL"
    with pytest.raises(GaitError, match="BR"):
        GaitSequence("BR")


def test_plans_follow_the_sequence_and_walk(robot: RobotModel) -> None:
    planner = FootstepPlanner.from_column(_COLUMN, 0, robot)
    feet, base = _standing(robot, -0.45, 0.0, 0.0)
    legs = []
    for _ in range(8):
        plan = planner.next_footstep(feet, base, 0.0, np.array([0.05, 0.0]))
        legs.append(plan.leg)
        assert LEG_NAMES[plan.leg_index] == plan.leg
        feet[plan.leg_index] = plan.target_foot_in_world
        base[:2] = plan.body_shift_target_in_world
    assert legs == [*SWING_ORDER, *SWING_ORDER]
    assert base[0] > -0.45 + 0.1  # the body moved forward with the feet


def test_raibert_target_away_from_obstacles(robot: RobotModel) -> None:
    config = FootstepPlannerConfig()
    huge = FootholdRegion((0.0, 0.0), 100.0, (50.0, 50.0), 0.0, 0.1, 0.1)
    reach = LegReach.from_robot_model(robot)
    planner = FootstepPlanner(huge, _COLUMN.trays[0].height + reach.geometry.foot_radius, reach)
    feet, base = _standing(robot, 0.0, 0.0, 0.4)
    nu = np.array([0.03, -0.02])
    plan = planner.next_footstep(feet, base, 0.4, nu)
    nominal = planner.reach.geometry.nominal_foot_in_base(plan.leg_index)
    c, s = math.cos(0.4), math.sin(0.4)
    expected = (
        plan.body_shift_target_in_world
        + np.array([c * nominal[0] - s * nominal[1], s * nominal[0] + c * nominal[1]])
        + config.raibert_gain * nu * config.stance_duration / 2
    )
    np.testing.assert_allclose(plan.raibert_target_in_world[:2], expected, atol=1e-12)
    np.testing.assert_allclose(plan.target_foot_in_world, plan.raibert_target_in_world)
    assert not (plan.moved_out_of_manway or plan.pulled_into_tray or plan.clamped_to_reach)


def test_random_states_give_safe_targets_and_supported_body_shifts(robot: RobotModel) -> None:
    planner = FootstepPlanner.from_column(_COLUMN, 0, robot)
    region, reach = planner.region, planner.reach
    rng = np.random.default_rng(40)
    counts = dict.fromkeys(("moved", "pulled", "clamped", "kept"), 0)
    for _ in range(1500):
        angle, radius = rng.uniform(-math.pi, math.pi), 0.75 * math.sqrt(rng.uniform())
        yaw = rng.uniform(-math.pi, math.pi)
        feet, base = _standing(robot, radius * math.cos(angle), radius * math.sin(angle), yaw)
        feet[:, :2] += rng.normal(0.0, 0.03, (4, 2))
        nu = rng.uniform(-0.1, 0.1, 2)
        planner.sequence.phase = int(rng.integers(4))
        plan = planner.next_footstep(feet, base, yaw, nu)
        target = plan.target_foot_in_world
        assert region.contains(target[:2])
        assert not region.in_manway_box(target[:2])
        assert math.hypot(*(target[:2] - region.tray_center_in_world)) <= region.radius + 1e-12
        assert target[2] == pytest.approx(_COLUMN.trays[0].height + FOOT_RADIUS)
        base_touchdown = np.append(plan.body_shift_target_in_world, base[2])
        if not plan.kept_foot:
            assert reach.is_reachable(plan.leg_index, target, base_touchdown, yaw)
        if plan.safe_support is not None:
            margin = plan.support.stability_margin(plan.body_shift_target_in_world)
            assert margin >= planner.config.support_margin - 1e-9
        stance = [k for k in range(4) if k != plan.leg_index]
        np.testing.assert_allclose(plan.support.vertices_in_world, feet[stance, :2])
        np.testing.assert_allclose(plan.swing.sample(0.0)[0], feet[plan.leg_index])
        np.testing.assert_allclose(plan.swing.sample(plan.swing.duration)[0], target)
        counts["moved"] += plan.moved_out_of_manway
        counts["pulled"] += plan.pulled_into_tray
        counts["clamped"] += plan.clamped_to_reach
        counts["kept"] += plan.kept_foot
    assert counts["moved"] > 50 and counts["pulled"] > 20  # both rules were exercised


def test_a_step_toward_the_manway_lands_outside_the_red_box(robot: RobotModel) -> None:
    planner = FootstepPlanner.from_column(_COLUMN, 0, robot)
    # facing the manway, front feet 10 cm from the grown box, walking at it
    feet, base = _standing(robot, -0.25, 0.0, 0.0)
    plan = planner.next_footstep(feet, base, 0.0, np.array([0.1, 0.0]))
    assert plan.leg == "FL" and plan.moved_out_of_manway
    assert planner.region.contains(plan.target_foot_in_world[:2])
    assert plan.raibert_target_in_world[0] > plan.target_foot_in_world[0]


def test_from_column_takes_the_legs_from_the_robot_and_the_margins_from_the_config(
    robot: RobotModel,
) -> None:
    config = FootstepPlannerConfig(foothold_rim_margin=0.08, manway_buffer=0.07, clearance=0.002)
    planner = FootstepPlanner.from_column(_COLUMN, 0, robot, config)
    assert planner.reach.geometry == LegGeometry.from_robot_model(robot)
    assert planner.foot_height_in_world == _COLUMN.trays[0].height + FOOT_RADIUS
    region = planner.region
    assert region.radius == pytest.approx(_COLUMN.tray_radius - config.foothold_rim_margin)
    manway = _COLUMN.trays[0].manway
    assert region.half_length == pytest.approx(manway.length / 2 + config.manway_buffer)
    assert region.half_width == pytest.approx(manway.width / 2 + config.manway_buffer)
    assert region.clearance == config.clearance
    # another robot, another geometry: nominal footholds and foot height follow it
    stretched = FootstepPlanner.from_column(_COLUMN, 0, stretched_robot(), config)
    assert stretched.reach.geometry != planner.reach.geometry
    assert stretched.foot_height_in_world == pytest.approx(_COLUMN.trays[0].height + 0.03)
    for i in range(4):
        assert stretched.reach.geometry.nominal_foot_in_base(i)[0] == pytest.approx(
            1.1 * planner.reach.geometry.nominal_foot_in_base(i)[0]
        )


def test_bad_inputs_are_rejected(robot: RobotModel) -> None:
    planner = FootstepPlanner.from_column(_COLUMN, 0, robot)
    with pytest.raises(GaitError, match="expected feet"):
        planner.next_footstep(np.zeros((3, 3)), np.zeros(3), 0.0, np.zeros(2))
    with pytest.raises(GaitError, match="finite"):
        planner.next_footstep(np.zeros((4, 3)), np.zeros(3), math.nan, np.zeros(2))
    with pytest.raises(GaitError, match="swing_duration"):
        FootstepPlannerConfig(swing_duration=0.0)
    with pytest.raises(GaitError, match="foothold_rim_margin"):
        FootstepPlannerConfig(foothold_rim_margin=-0.01)
    with pytest.raises(GaitError, match="fallback_samples"):
        FootstepPlannerConfig(fallback_samples=0)
    with pytest.raises(GaitError, match="fallback_radius_ratios"):
        FootstepPlannerConfig(fallback_radius_ratios=(0.5, 1.2))
