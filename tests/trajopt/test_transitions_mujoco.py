"""Physics acceptance: the committed transitions played in MuJoCo by the player's controller.

:func:`player.trials.play_transition` places the robot at the trajectory's first knot and
plays it with the paper's transition controller: joint PD on the trajectory's ``q_d, v_d``
plus the **optimised torque** ``tau_ff`` as feed-forward (gravity compensation alone cannot
set how the load is shared between the feet and the wheel), the drivers clipping to the
actuator limits, then holds the last knot for a second.

The bounds are the README's figures with a small stated allowance each, so the README
cannot claim more than is tested.
"""

from __future__ import annotations

import numpy as np
import pytest

from models import RobotModel, default_column
from player.behaviours.transition_outcome import TransitionOutcome
from player.trials import play_transition

pytestmark = pytest.mark.slow

FEET_ON_PLATE = 0.003  # [m] README: feet within 2.3 mm of the plate; 0.7 mm allowance
BASE_FROM_PLAN = 0.02  # [m] README: base within 1.6 cm of the plan
LEVEL = 0.04  # [rad] README: level (measured roll, pitch <= 0.031 rad)
TORQUE_RATIO = 0.6  # [-] README: demanded torque at most 0.56 of the limits, before clipping


@pytest.fixture(scope="module")
def outcomes() -> dict[str, TransitionOutcome]:
    robot, column = RobotModel(), default_column()
    results = {name: play_transition(robot, column, name) for name in ("down", "up")}
    for name, result in results.items():  # the report the README's figures come from
        print(
            f"{name}: feet {np.abs(result.feet_heights - result.feet_heights.mean()).max():.4f}"
            f" m spread, base {result.base_error:.4f} m, roll/pitch {result.roll_pitch}, "
            f"torque {result.max_torque_ratio:.3f}, unscheduled {result.unscheduled_contacts}"
        )
    return results


@pytest.mark.parametrize(("name", "target_tray"), [("down", 1), ("up", 0)])
def test_transition_reaches_the_target_tray(
    outcomes: dict[str, TransitionOutcome], name: str, target_tray: int
) -> None:
    """All four feet on the target plate, level, near the plan, torques in limits."""
    result = outcomes[name]
    assert result.fault == ""
    height = default_column().trays[target_tray].height
    np.testing.assert_allclose(result.feet_heights, height, atol=FEET_ON_PLATE)
    roll, pitch = result.roll_pitch
    assert abs(roll) < LEVEL and abs(pitch) < LEVEL
    assert result.base_error < BASE_FROM_PLAN
    assert result.max_torque_ratio <= TORQUE_RATIO
    assert result.time_over_torque_limit == 0.0


@pytest.mark.parametrize("name", ["down", "up"])
def test_trunk_never_touches_the_plates(outcomes: dict[str, TransitionOutcome], name: str) -> None:
    assert not outcomes[name].trunk_touched_plate
    assert not any(geom.startswith("trunk") for geom in outcomes[name].unscheduled_contacts)


def test_down_touches_the_plates_only_with_its_contact_geoms(
    outcomes: dict[str, TransitionOutcome],
) -> None:
    """During *down* only feet and the wheel touch a plate, and outside their scheduled
    windows (+-50 ms around touch-down and lift-off) for at most 0.15 s each. Measured:
    the wheel 0.11 s (README). *up* is not bounded here: its arm boom touches a plate for
    about 0.9 s, which the verified-library issue is to remove."""
    contact_geoms = ("_foot_geom", "arm_wheel_geom")
    unscheduled = outcomes["down"].unscheduled_contacts
    assert all(any(part in geom for part in contact_geoms) for geom in unscheduled), unscheduled
    assert max(unscheduled.values(), default=0.0) <= 0.15, unscheduled
