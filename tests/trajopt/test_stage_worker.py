"""Stages built in a child process: the same iterates as in this process, clear errors."""

from __future__ import annotations

import os
import signal
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from models import RobotModel
from trajopt.collocation_config import CollocationConfig
from trajopt.exceptions import TrajoptError
from trajopt.guess import constant_guess
from trajopt.knot_functions import KnotFunctions
from trajopt.scene import ManwayScene
from trajopt.solve import SolverConfig
from trajopt.stage_worker import BackgroundStage, LocalStage, StageSpec
from trajopt.transitions import coarse, ready_configuration, transition_specs


@pytest.fixture(scope="module")
def spec() -> StageSpec:
    """The first three phases of *down* (reach, approach, load the wheel) at 5 intervals,
    rough cover, a few IPOPT iterations: small enough to build in seconds."""
    down = transition_specs(n_phases=3)["down"]
    return StageSpec(
        phases=coarse(down.phases, 0.5),
        scene=ManwayScene(),
        collocation=CollocationConfig().rough(),
        end_mode=down.end_mode,
        label="test stage",
        solver=replace(SolverConfig(), max_iter=8, print_every=0),
    )


def _start(robot: RobotModel, knots: KnotFunctions, spec: StageSpec):
    q = ready_configuration(robot, ManwayScene())
    return constant_guess(knots, spec.phases, q), q


def test_a_background_stage_gives_the_iterates_of_a_local_one(
    robot: RobotModel, knots: KnotFunctions, spec: StageSpec
) -> None:
    """The same iterates, to rounding: with MUMPS's pivot threshold at 1e-8 the last bits
    depend on the process's state, likely its heap (in a fresh process they were
    identical; after the rest of the suite the objective differed by 6e-9 after 8
    iterations)."""
    guess, q = _start(robot, knots, spec)
    with BackgroundStage(spec) as stage:
        remote = stage.solve(guess, q)
    with LocalStage(robot, knots, spec) as stage:
        local = stage.solve(guess, q)
    assert remote.report.iterations == local.report.iterations == 8
    assert remote.report.objective == pytest.approx(local.report.objective, rel=1e-7)
    for name in ("q", "v", "tau", "forces", "t"):
        np.testing.assert_allclose(
            getattr(remote, name), getattr(local, name), rtol=1e-6, atol=1e-8, err_msg=name
        )


def test_an_error_in_the_child_names_the_stage(
    robot: RobotModel, knots: KnotFunctions, spec: StageSpec
) -> None:
    guess, q = _start(robot, knots, spec)
    with BackgroundStage(spec) as stage, pytest.raises(TrajoptError, match=r"\[test stage\]"):
        stage.solve(replace(guess, q=guess.q[:, :5]), q)  # q of the wrong width


def test_a_dead_child_is_reported_with_its_exit_code(
    robot: RobotModel, knots: KnotFunctions, spec: StageSpec
) -> None:
    guess, q = _start(robot, knots, spec)
    with BackgroundStage(spec) as stage:
        assert stage.pid is not None
        os.kill(stage.pid, signal.SIGKILL)
        with pytest.raises(TrajoptError, match=r"\[test stage\] .*died \(exit code -9\)"):
            stage.solve(guess, q)


def test_closing_an_unused_stage_ends_its_child(spec: StageSpec) -> None:
    stage = BackgroundStage(spec)
    stage.close()
    assert not stage.running


def _catches_sigint(pid: int) -> bool | None:
    """Whether process ``pid`` has a handler for SIGINT (None once it is gone)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught.split()[1], 16) >> (signal.SIGINT - 1) & 1)


@pytest.mark.skipif(sys.platform != "linux", reason="reads the child's signal mask from /proc")
def test_a_child_ended_by_ctrl_c_raises_keyboard_interrupt(
    robot: RobotModel, knots: KnotFunctions, spec: StageSpec
) -> None:
    """Once the child serves its stage, SIGINT is left to the system (it ends the child at
    once, even inside CasADi's build); the parent, waiting for the solution, raises
    KeyboardInterrupt rather than a "died" error."""
    guess, q = _start(robot, knots, spec)
    with BackgroundStage(spec) as stage:
        assert stage.pid is not None
        deadline = time.monotonic() + 60.0
        while _catches_sigint(stage.pid) is not True and time.monotonic() < deadline:
            time.sleep(0.005)  # the interpreter starts and installs Python's handler
        while _catches_sigint(stage.pid) and time.monotonic() < deadline:
            time.sleep(0.005)  # ... which the stage's child gives back to the system
        assert _catches_sigint(stage.pid) is False, "the child still catches SIGINT"
        os.kill(stage.pid, signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):
            stage.solve(guess, q)
        assert not stage.running
