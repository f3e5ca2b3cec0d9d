"""The continuation seed (:mod:`trajopt.continuation`): when the committed *down* serves,
what it holds on the NLP's knots, and the spacing steps."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from models import INCH, RobotModel, default_column
from tests.trajopt.test_committed_nlp import in_transition_frame, schedules
from trajopt.continuation import (
    CONTINUATION_STEP,
    guess_from_trajectory,
    library_seed,
    spacing_steps,
)
from trajopt.scene import ManwayScene
from trajopt.transitions import coarse, transition_specs


def test_spacing_steps_end_at_the_target_within_the_step() -> None:
    s22, s24, s26 = 22 * INCH, 24 * INCH, 26 * INCH
    assert spacing_steps(s22, s24) == pytest.approx([s24])
    assert spacing_steps(s22, s26) == pytest.approx([s24, s26])
    steps = spacing_steps(s22, 26.5 * INCH)
    assert len(steps) == 3 and steps[-1] == pytest.approx(26.5 * INCH)
    assert np.all(np.abs(np.diff([s22, *steps])) <= CONTINUATION_STEP + 1e-12)
    assert spacing_steps(s26, s22) == pytest.approx([s24, s22])


def test_the_committed_down_seeds_only_another_spacing(robot: RobotModel) -> None:
    phases = schedules()["down"]
    default = ManwayScene.from_column(default_column())
    assert library_seed(robot, default, phases) is None  # the default column: from scratch
    wider = dataclasses.replace(default, spacing=24 * INCH, hole_width=16 * INCH)
    assert library_seed(robot, wider, phases) is None  # the start pose is the seed's
    seed = library_seed(robot, dataclasses.replace(default, spacing=24 * INCH), phases)
    assert seed is not None and seed.scene == default
    committed = in_transition_frame("down")
    np.testing.assert_allclose(seed.guess.q, committed.q, atol=1e-12)
    np.testing.assert_allclose(seed.guess.v, committed.v)
    assert [len(a) for a in seed.guess.accelerations] == [p.n_intervals + 1 for p in phases]
    assert [f.shape for f in seed.guess.forces] == [(p.n_intervals + 1, 5, 3) for p in phases]
    assert seed.guess.durations.sum() == pytest.approx(committed.t[-1] - committed.t[0])


def test_a_file_on_another_schedule_is_refused() -> None:
    coarser = coarse(transition_specs()["down"].phases, 0.5)
    with pytest.raises(ValueError, match="knots in"):
        guess_from_trajectory(in_transition_frame("down"), coarser)
