"""The contact-sequence MIQP: the paper's constraints hold in its solutions, its failures
name what failed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trajopt.exceptions import SequenceError
from trajopt.intermediate import LIMB_WEIGHTS, LIMBS, SequenceConfig, solve_contact_sequence
from trajopt.intermediate.entries import (
    IntermediateConfig,
    MotionBuilder,
    _grounded,
    _put_wheel_down,
    _rest_point,
)
from trajopt.intermediate.limb_places import sequence_problem


@pytest.fixture(scope="module")
def problems(robot, scene, ends):
    """name -> (problem, joints start, joints target, limits) as build_motion makes them."""
    config = IntermediateConfig()
    out = {}
    for name, (q_start, q_target) in ends.items():
        builder = MotionBuilder(
            robot, q_start, _grounded(robot, scene, q_start), config.timing, name
        )
        if builder.anchor["wheel"] is None and "wheel" not in _grounded(robot, scene, q_target):
            _put_wheel_down(builder, _rest_point(builder, scene, config), name)
        out[name] = sequence_problem(name, robot, scene, builder.q, q_target)
    return out


@pytest.fixture(scope="module")
def sequences(problems):
    return {name: solve_contact_sequence(*args) for name, args in problems.items()}


@pytest.mark.parametrize("name", ["pre_down", "post_down", "pre_up", "post_up"])
def test_the_solution_meets_the_papers_constraints(sequences, name):
    sequence = sequences[name]
    c = sequence.c
    assert sequence.horizon == 6  # all five limbs move: wheel, RL, RR and the front pair
    # integer domains: {0, 2} for wheel, RL, RR; {0, 1} for FL, FR
    for i, weight in enumerate(LIMB_WEIGHTS):
        assert set(np.unique(c[:, i])) <= {0, weight}
    sums = c.sum(axis=1)
    assert sums[0] == 0 and sums[-1] == 0
    assert np.all(sums[1:-1] == 2)
    # each limb reaches its target once and stays; the front legs move together
    assert np.all(sequence.at_target[-1])
    assert np.all(np.diff(sequence.at_target.astype(int), axis=0) >= 0)
    np.testing.assert_array_equal(c[:, LIMBS.index("FL")], c[:, LIMBS.index("FR")])
    # the base starts and ends at the two knots
    problem = sequence.problem
    np.testing.assert_allclose(sequence.base[0], problem.base_start, atol=1e-6)
    np.testing.assert_allclose(sequence.base[-1], problem.base_target, atol=1e-6)


@pytest.mark.parametrize("name", ["pre_down", "post_up"])
def test_the_com_keeps_its_margin_inside_each_steps_support(sequences, name):
    sequence = sequences[name]
    margin = SequenceConfig().support_margin
    # evaluated on the MIQP's own (linearised) CoM against the true convex hull: the
    # octagon's vertices inside the hull put the margin disk inside it
    assert sequence.margin.min() >= margin - 1e-6
    assert sequence.solve_time < 2.0 and sequence.nodes >= 1


def test_the_wheel_supports_the_front_pair_in_pre_down(sequences):
    """The front legs can only move with a third support: the wheel, put down first."""
    sequence = sequences["pre_down"]
    wheel, front = LIMBS.index("wheel"), LIMBS.index("FL")
    step_front = int(np.argmax(sequence.c[:, front] > 0))
    step_wheel = int(np.argmax(sequence.c[:, wheel] > 0))
    assert step_front < step_wheel


def test_big_m_constants_come_from_the_joint_limits(problems, sequences, robot):
    _, _, _, limits = problems["pre_down"]
    m = sequences["pre_down"].big_m
    for i, limb in enumerate(LIMBS):
        lower, upper = limits[i]
        assert m[f"M_q {limb}"] == pytest.approx(float(np.max(upper - lower)))
    assert m["convex weight"] == 1.0


def test_an_impossible_margin_names_the_entry_horizons_and_limbs(problems):
    config = dataclasses.replace(SequenceConfig(), support_margin=0.30)
    with pytest.raises(
        SequenceError,
        match=r"pre_down: no contact sequence moves wheel, FL, FR, RL, RR.*horizons \[6\]",
    ):
        solve_contact_sequence(*problems["pre_down"], config)


def test_a_limb_already_at_its_target_shortens_the_horizon(problems):
    """The wheel's start made its target: the other four (RL, RR, the front pair) need
    three steps, so the horizon grows from 2 + ceil(6 / 2) = 5 and stops there."""
    problem, js, jt, limits = problems["post_down"]
    wheel = LIMBS.index("wheel")
    target = problem.limb_target.copy()
    target[wheel] = problem.limb_start[wheel]
    on_plate = problem.target_on_plate.copy()
    on_plate[wheel] = problem.start_on_plate[wheel]
    jt = list(jt)
    jt[wheel] = js[wheel]
    moved = dataclasses.replace(problem, limb_target=target, target_on_plate=on_plate)
    sequence = solve_contact_sequence(moved, js, jt, limits)
    assert sequence.horizons_tried == (5,)
    assert sequence.c[:, wheel].sum() == 0
