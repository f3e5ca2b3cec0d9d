"""Every committed library entry moves every actuated joint within its velocity limit.

The player sends each sample's ``v`` (and interpolates ``q`` linearly between samples), and
the safety layer (``player/backends/safety_layer.py``) clamps a rate beyond the model's
``velocityLimit``: a plan that asks for more does something else in physics. The limit
that binds is the lead screw's 0.1 m/s (``arm_extend_joint``); the motors' 21 rad/s is far.

* The transitions (``down``, ``up``) bound the rates in their NLP: within IPOPT's
  ``constr_viol_tol``.
* The intermediate motions are built at most ``RATE_FRACTION`` (90 %) of the limit
  (:meth:`trajopt.intermediate.motion_builder.MotionBuilder._timed`); the library as
  committed before that had the lead screw at 20 times its limit in one sample of
  ``post_down`` (0.039 -> 0 m in 20 ms).

These tests only load the committed files (plus two small builder cases).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import library
from models import default_column
from tests.library.committed_plans import CONSTR_VIOL_TOL
from trajopt.exceptions import TrajoptError
from trajopt.intermediate import INTERMEDIATE_NAMES
from trajopt.intermediate.limb_places import limb_q_indices
from trajopt.intermediate.motion_builder import RATE_FRACTION, MotionBuilder
from trajopt.intermediate.sequence_problem import LIMBS

ENTRIES = ("down", "up", *INTERMEDIATE_NAMES)


@pytest.fixture(scope="module")
def committed(robot):
    directory = library.directory_for(default_column())
    return {name: library.load(name, directory=directory) for name in ENTRIES}


def _bound(robot, name: str) -> np.ndarray:
    """[SI] (n actuated,) the largest |rate| allowed to entry ``name``'s joints."""
    limit = robot.model.velocityLimit[np.asarray(robot.actuated_v_indices)]
    if name in INTERMEDIATE_NAMES:
        return RATE_FRACTION * limit + 1e-9
    return limit + CONSTR_VIOL_TOL


def _worst(robot, name: str, v: np.ndarray, t: np.ndarray) -> str:
    """Which joint is furthest over its bound, and when (for the failure message)."""
    ratio = np.abs(v) / _bound(robot, name)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    joint = robot.actuated_joint_names[j]
    bound = _bound(robot, name)[j]
    return f"{name}: {joint} at {abs(v[k, j]):.4g} (bound {bound:.4g}) at t = {t[k]:.2f} s"


@pytest.mark.parametrize("name", ENTRIES)
def test_every_knots_rate_is_within_the_velocity_limit(robot, committed, name):
    trajectory = committed[name]
    v = trajectory.v[:, np.asarray(robot.actuated_v_indices)]
    assert np.all(np.abs(v) <= _bound(robot, name)), _worst(robot, name, v, trajectory.t)


@pytest.mark.parametrize("name", ENTRIES)
def test_the_rate_between_knots_is_within_the_velocity_limit(robot, committed, name):
    """The player interpolates ``q`` linearly between knots: that slope too."""
    trajectory = committed[name]
    q, t = trajectory.q, trajectory.t
    slope = np.array(
        [pin.difference(robot.model, q[k], q[k + 1]) / (t[k + 1] - t[k]) for k in range(len(t) - 1)]
    )[:, np.asarray(robot.actuated_v_indices)]
    assert np.all(np.abs(slope) <= _bound(robot, name)), _worst(robot, name, slope, t[:-1])


def _standing_builder(robot) -> MotionBuilder:
    q = robot.standing_configuration()
    return MotionBuilder(robot, q, set(LIMBS[1:]), name="test")


def test_a_long_arm_move_is_slowed_to_the_lead_screws_limit(robot):
    """30 cm of lead screw asked in the default 2 s (0.28 m/s at the min-jerk's peak) takes
    1.875 * 0.3 / 0.09 = 6.25 s at least."""
    builder = _standing_builder(robot)
    arm = limb_q_indices(robot, "wheel")
    extend = robot.joint_q_index("arm_extend_joint")
    joints = builder.q[arm].copy()
    joints[list(arm).index(extend)] = 0.3
    builder.move_arm(joints)
    q = np.array(builder.samples)
    duration = (len(q) - 1) * builder.timing.dt
    assert duration >= 1.875 * 0.3 / (RATE_FRACTION * 0.1) - builder.timing.dt
    assert duration <= 1.1 * 1.875 * 0.3 / (RATE_FRACTION * 0.1)
    assert q[-1, extend] == pytest.approx(0.3)
    assert builder.rate_ratio(q)[0] <= RATE_FRACTION


def test_a_jump_that_slowing_cannot_remove_is_an_error(robot):
    """A segment whose first sample jumps (as the fork-down IK did from a transition's
    posture) is not stretched forever, nor clipped: the build fails naming the joint."""
    builder = _standing_builder(robot)
    jumped = builder.q.copy()
    jumped[robot.joint_q_index("arm_extend_joint")] += 0.04

    def path(n: int) -> list[np.ndarray]:
        return [jumped.copy() for _ in range(n)]

    message = r"test step 0 \(jump\): arm_extend_joint moves at 20.00 times .*\(a jump\)"
    with pytest.raises(TrajoptError, match=message):
        builder._timed(0.2, path, "jump")
