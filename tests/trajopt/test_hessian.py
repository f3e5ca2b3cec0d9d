"""The block Lagrangian Hessian equals CasADi's Hessian of the whole NLP."""

from __future__ import annotations

from dataclasses import replace

import casadi as cs
import numpy as np
import pytest

from models import RobotModel
from trajopt.collocation import TransitionProblem, build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.exceptions import TrajoptError
from trajopt.hessian import lagrangian_hessian
from trajopt.knot_functions import KnotFunctions
from trajopt.pipeline import keyframe_phases
from trajopt.scene import ManwayScene
from trajopt.transitions import down_phases, transition_specs


def _problem(robot: RobotModel, knots: KnotFunctions, cover: str, static: bool):
    """Every phase of *down*: its keyframes (all but the approach phase), or two intervals
    per phase (the fewest with a knot inside each phase; the approach phase's one), so
    every contact set's exemptions are in the clearance rows."""
    down = transition_specs()["down"]
    two_intervals = tuple(p if p.approach else p.with_intervals(2) for p in down.phases)
    phases = keyframe_phases(down.phases) if static else two_intervals
    expected = [p.name for p in down_phases() if not (static and p.approach)]
    assert [p.name for p in phases] == expected
    config = CollocationConfig() if cover == "fine" else CollocationConfig().rough()
    start = "ready" if static else "fixed"
    return build_transition_problem(
        robot, knots, phases, ManwayScene(), config, down.end_mode, static, start
    )


def _casadi_hessian(problem: TransitionProblem) -> cs.Function:
    opti = problem.opti
    nlp = cs.Function("nlp", [opti.x, opti.p], [opti.f, opti.g]).expand()
    x, p = cs.SX.sym("x", opti.nx), cs.SX.sym("p", opti.np)
    lam_f, lam_g = cs.SX.sym("lam_f"), cs.SX.sym("lam_g", opti.ng)
    f, g = nlp(x, p)
    hessian = cs.triu(cs.hessian(lam_f * f + cs.dot(lam_g, g), x)[0])
    return cs.Function("reference", [x, p, lam_f, lam_g], [hessian])


@pytest.mark.parametrize(
    ("cover", "static"),
    [
        ("fine", False),  # the stages that use it
        pytest.param("rough", False, marks=pytest.mark.slow),  # ~30 s, the same code paths
        ("rough", True),
    ],
)
def test_the_block_hessian_is_casadis_hessian(
    robot: RobotModel, knots: KnotFunctions, cover: str, static: bool
) -> None:
    problem = _problem(robot, knots, cover, static)
    opti = problem.opti
    first, last = problem.clearance_rows
    assert 0 < first < last <= opti.ng  # the clearance rows are found
    blocks, reference = lagrangian_hessian(problem, knots), _casadi_hessian(problem)
    assert blocks.sparsity_out(0) == reference.sparsity_out(0)
    rng = np.random.default_rng(3)
    for _ in range(3):  # random points, parameters and multipliers
        args = (rng.normal(size=opti.nx), rng.normal(size=opti.np), 0.7, rng.normal(size=opti.ng))
        ours = np.asarray(cs.DM(blocks(*args)).full())
        theirs = np.asarray(cs.DM(reference(*args)).full())
        scale = np.max(np.abs(theirs))
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * scale)
        lam_g = args[3].copy()
        lam_g[first:last] = 0.0  # without the clearance rows' curvature: a different matrix
        others = np.asarray(cs.DM(reference(args[0], args[1], args[2], lam_g)).full())
        assert np.max(np.abs(theirs - others)) > 1e-3 * scale


def test_clearance_rows_that_do_not_match_the_checks_are_refused(
    robot: RobotModel, knots: KnotFunctions
) -> None:
    problem = _problem(robot, knots, "rough", static=True)
    first, last = problem.clearance_rows
    with pytest.raises(TrajoptError, match="clearance rows"):
        lagrangian_hessian(replace(problem, clearance_rows=(first, last - 1)), knots)
