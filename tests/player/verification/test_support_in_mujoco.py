"""Support margin and foot slip measured in MuJoCo on a robot held standing on tray 0.

In the nominal stance the CoM is 13 cm inside the feet and nothing slips; with the front
left foot lifted the CoM is on the diagonal of the three others and the robot tips over:
a pre-motion doing that fails. One second of robot time each (~0.2 s of wall time).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel, default_column
from player.backends import MujocoBackend
from player.behaviours import Hold, HoldConfig
from player.behaviours.support_monitor import SupportMonitor
from player.messages import SupportContacts
from player.runner import Runner
from player.verification.criteria import judge
from tests.player.verification.outcomes import outcome


@pytest.fixture(scope="module")
def backend():
    with MujocoBackend(default_column(), RobotModel()) as backend:
        yield backend


def _hold_standing(
    backend: MujocoBackend, lift_front_left: bool = False
) -> tuple[SupportMonitor, SupportContacts]:
    """Hold the nominal stance on tray 0 for 1 s (the front left foot folded up if asked);
    the support monitor as the verify harness feeds it, and the last sample."""
    robot, column = backend.robot, backend.column
    x, y, yaw = column.robot_start
    q = robot.standing_configuration(
        column.center[0] + x, column.center[1] + y, yaw, ground_height=column.trays[0].height
    )
    if lift_front_left:
        q[robot.joint_q_index("FL_thigh_joint")] += 0.6  # [rad]
        q[robot.joint_q_index("FL_calf_joint")] -= 0.8  # [rad] foot ~10 cm up
    backend.reset()
    measurement = backend.set_state(q, np.zeros(robot.nv))
    monitor = SupportMonitor(tuple(backend.contact_geoms()), start_time=measurement.time)

    def on_tick(state, _command) -> None:  # noqa: ANN001
        if monitor.due(state.time):
            monitor.add(state.time, backend.support_contacts())

    runner = Runner(backend, robot, on_tick=on_tick)
    runner.adopt(measurement)
    result = runner.run(Hold(robot, q, HoldConfig(duration=1.0)))
    assert result.ok, result.reason
    return monitor, backend.support_contacts()


def test_the_nominal_stance_keeps_its_com_13_cm_inside_and_its_feet_still(backend):
    monitor, last = _hold_standing(backend)
    robot = backend.robot
    assert monitor.margin > 0.10  # [m] measured 0.129: the half-width of the stance
    assert monitor.margin_contacts == 4
    assert set(monitor.slip) == {"FL_foot", "FR_foot", "RL_foot", "RR_foot"}
    assert max(monitor.slip.values()) < 0.001  # [m] measured 0.14 mm
    # The four feet carry the robot's weight (nothing else touches the plate).
    assert np.array_equal(np.sort(last.support_of_contact), [0, 1, 2, 3])
    weight = pin.computeTotalMass(robot.model) * np.linalg.norm(robot.model.gravity.linear)
    assert last.normal_forces.sum() == pytest.approx(weight, rel=0.02)
    assert judge(outcome(**_support_fields(monitor)), kind="pre_motion")[1] == []


def test_a_lifted_foot_leaves_the_com_outside_and_a_pre_motion_doing_it_fails(backend):
    monitor, _ = _hold_standing(backend, lift_front_left=True)
    assert monitor.margin < 0.0  # [m] 8 mm inside at 20 ms, then it tips past the diagonal
    failed = judge(outcome(**_support_fields(monitor)), kind="post_motion")[1]
    assert any(f.startswith("support_margin: ") and "CoM at t = " in f for f in failed), failed
    assert judge(outcome(**_support_fields(monitor)), kind="transition_down")[1] == []


def _support_fields(monitor: SupportMonitor) -> dict:
    return dict(
        support_margin=monitor.margin,
        support_margin_time=monitor.margin_time,
        support_margin_contacts=monitor.margin_contacts,
        foot_slip=dict(monitor.slip),
        foot_slip_time=dict(monitor.slip_time),
    )
