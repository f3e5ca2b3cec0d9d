"""The runner: one tick loop, faults handled by class, events out, the log readable after."""

from __future__ import annotations

import numpy as np
import pytest

from models import RobotModel
from player.backends import MockBackend
from player.behaviours import Behaviour, Status
from player.behaviours.hold import HOLD_GAINS
from player.control import InfeasibleQPError
from player.exceptions import SensorError
from player.logging import McapLogger, read_log, topics
from player.messages import MotorCommand
from player.runner import Fault, Runner, RunnerConfig


class Scripted(Behaviour):
    """Sends a torque command for ``ticks`` ticks, then raises ``error`` or finishes."""

    name = "scripted"

    def __init__(
        self,
        n_act: int,
        ticks: int,
        error: Exception | None = None,
        fail: bool = False,
        tau: float = 1.0,
    ) -> None:
        super().__init__()
        self.command = MotorCommand.torque(np.full(n_act, tau))
        self.ticks, self.error, self.fail, self.count = ticks, error, fail, 0

    def tick(self, state):
        if self.count == self.ticks:
            if self.error is not None:
                raise self.error
            self.finish(Status.FAILED if self.fail else Status.DONE, "scripted end")
            return None
        self.count += 1
        if self.count == 1:
            self.emit(state.time, "first tick", value=1.0)
        return self.command

    def log(self, sink, state):
        sink.log_sample("/scripted", state.time, count=self.count)


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def make(robot, **kwargs):
    backend = MockBackend(robot, robot.standing_configuration(0.0, 0.0, 0.0), **kwargs)
    events = []
    runner = Runner(
        backend, robot, config=RunnerConfig(hold_time=0.05, damp_time=0.03), on_event=events.append
    )
    runner.reset()
    return backend, runner, events


def test_a_behaviour_runs_to_done_with_events_and_torque_figures(robot):
    backend, runner, events = make(robot)
    n = len(robot.actuated_joint_names)
    result = runner.run(Scripted(n, 20, tau=0.0))
    assert result.ok and result.ticks == 20 and len(backend.commands) == 20
    assert result.state.time == pytest.approx(0.02)
    assert [e.text for e in events] == ["first tick"]
    over = runner.run(Scripted(n, 7, tau=1e3))  # demands far beyond every limit
    assert over.max_torque_ratio == pytest.approx(np.max(1e3 / robot.tau_max))
    assert over.time_over_torque_limit == pytest.approx(0.007)


def test_a_controller_failure_holds_the_measured_posture(robot):
    backend, runner, events = make(robot)
    n = len(robot.actuated_joint_names)
    result = runner.run(
        Scripted(n, 5, error=InfeasibleQPError("QP_FBC infeasible", None, "infeasible"))
    )
    assert result.status is Status.FAILED and result.fault is Fault.CONTROL
    assert "scripted: QP_FBC infeasible" in result.reason
    held = backend.commands[5:]
    assert len(held) == 50  # hold_time / dt
    kp, _ = HOLD_GAINS.vectors(robot)
    act_q = [robot.joint_q_index(name) for name in robot.actuated_joint_names]
    for command in held:
        np.testing.assert_array_equal(command.kp, kp)
        np.testing.assert_array_equal(command.q, result.state.q[act_q])
    assert backend.damped == 0
    assert events[-1].text == "fault" and events[-1].fields["action"] == "hold"


def test_a_failed_status_holds_too(robot):
    backend, runner, events = make(robot)
    result = runner.run(Scripted(len(robot.actuated_joint_names), 3, fail=True))
    assert result.status is Status.FAILED and result.fault is Fault.NONE and not result.ok
    assert len(backend.commands) == 3 + 50 and backend.damped == 0
    assert events[-1].text == "behaviour failed"


def test_a_sensor_fault_damps_for_the_set_time_and_the_log_is_readable(robot, tmp_path):
    path = tmp_path / "fault.mcap"
    n = len(robot.actuated_joint_names)
    backend = MockBackend(
        robot,
        robot.standing_configuration(0.0, 0.0, 0.0),
        faults={4: SensorError("sensor value q[9] is nan: not finite")},
    )
    with McapLogger(path) as log:
        runner = Runner(backend, robot, config=RunnerConfig(damp_time=0.03), log=log)
        runner.reset()
        result = runner.run(Scripted(n, 100))
    assert result.fault is Fault.SENSOR and "q[9] is nan" in result.reason
    assert result.ticks == 4
    assert backend.damped == 30  # damp_time / dt, whatever the readings
    records = read_log(path)
    assert len(records[topics.STATE]) >= 1 and "/scripted" in records
    fault = [e for e in records[topics.EVENT] if e["text"] == "fault"]
    assert fault and fault[0]["action"] == "damp" and "q[9] is nan" in fault[0]["text_detail"]


def test_a_bug_in_a_behaviour_damps(robot):
    backend, runner, _ = make(robot)
    result = runner.run(Scripted(len(robot.actuated_joint_names), 2, error=KeyError("oops")))
    assert result.fault is Fault.SENSOR and "KeyError" in result.reason
    assert backend.damped == 30
