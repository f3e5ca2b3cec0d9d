"""Physics acceptance: the committed transitions played in MuJoCo by the player's controller.

:func:`player.trials.play_transition` places the robot at the trajectory's first
knot and plays it with the paper's transition controller: joint PD on the trajectory's
``q_d, v_d`` plus the **optimised torque** ``tau_ff`` as feed-forward (gravity
compensation alone cannot set how the load is shared between the feet and the wheel),
clipped to the actuator limits, then holds the last knot for a second.
"""

from __future__ import annotations

import numpy as np
import pytest

from models import RobotModel, default_column
from player.behaviours.transition_outcome import TransitionOutcome
from player.trials import play_transition

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def outcomes() -> dict[str, TransitionOutcome]:
    robot, column = RobotModel(), default_column()
    return {name: play_transition(robot, column, name) for name in ("down", "up")}


@pytest.mark.parametrize(("name", "target_tray"), [("down", 1), ("up", 0)])
def test_transition_reaches_the_target_tray(
    outcomes: dict[str, TransitionOutcome], name: str, target_tray: int
) -> None:
    """All four feet on the target plate, level, within 5 cm of the plan, torques in limits."""
    result = outcomes[name]
    assert result.fault == ""
    height = default_column().trays[target_tray].height
    np.testing.assert_allclose(result.feet_heights, height, atol=0.01)
    roll, pitch = result.roll_pitch
    assert abs(roll) < 0.2 and abs(pitch) < 0.2
    assert result.base_error < 0.05
    assert result.max_torque_ratio <= 1.0


@pytest.mark.parametrize("name", ["down", "up"])
def test_trunk_never_touches_the_plates(outcomes: dict[str, TransitionOutcome], name: str) -> None:
    assert not outcomes[name].trunk_touched_plate
