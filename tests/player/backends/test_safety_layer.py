"""The safety layer: clamps counted and reported, power limited, faults latch damping."""

import contextlib
import math
import time
from dataclasses import replace

import numpy as np
import pytest

from models import RobotModel
from player.backends import Backend, MockBackend
from player.backends.safety_layer import SafetyLayer
from player.backends.safety_limits import FIELDS, SafetyLimits
from player.behaviours.hold import Hold, HoldConfig
from player.exceptions import BackendError, SensorError
from player.messages import ImuReading, Measurement, MotorCommand
from player.runner import Fault, Runner, RunnerConfig

DT = 0.001


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


class Clock:
    """A wall clock that advances by ``period`` [s] at each reading."""

    def __init__(self, period: float = DT) -> None:
        self.now, self.period = 0.0, period

    def __call__(self) -> float:
        self.now += self.period
        return self.now


class Events:
    """Collects ``(time, text, fields)`` as the runner's ``event`` would take them."""

    def __init__(self) -> None:
        self.seen: list[tuple[float, str, dict]] = []

    def __call__(self, time_: float, text: str, **fields: object) -> None:
        self.seen.append((time_, text, fields))

    def texts(self, text: str) -> list[dict]:
        return [fields for _, seen, fields in self.seen if seen == text]


class PacketLoss(MockBackend):
    """No new packet while ``lost``: ``step`` repeats the last measurement."""

    lost = False

    def reset(self) -> Measurement:
        self.last = super().reset()
        return self.last

    def step(self, command: MotorCommand) -> Measurement:
        measurement = super().step(command)
        if not self.lost:
            self.last = measurement
        return self.last


def make(robot, backend=None, clock=None, **limits):
    backend = backend or MockBackend(robot, robot.standing_configuration(), dt=DT)
    events = Events()
    layer = SafetyLayer(
        backend, robot, SafetyLimits(**limits), on_event=events, clock=clock or Clock()
    )
    return layer, backend, events


def within_limits(robot, measurement: Measurement) -> MotorCommand:
    """Joint impedance at the measured posture, gains and torques well inside the bounds."""
    n = len(robot.actuated_joint_names)
    return MotorCommand(
        q=measurement.joint_position.copy(),
        dq=np.zeros(n),
        kp=np.full(n, 40.0),
        kd=np.full(n, 1.0),
        tau=np.linspace(-5.0, 5.0, n),
    )


def arrays(command: MotorCommand) -> list[np.ndarray]:
    return [getattr(command, field) for field in FIELDS]


def assert_damping(command: MotorCommand) -> None:
    """Pure damping: no position gain, no torque, no target rate, some rate gain."""
    assert np.all(command.kp == 0.0) and np.all(command.tau == 0.0)
    assert np.all(command.dq == 0.0) and np.all(command.kd > 0.0)


def test_a_command_within_limits_passes_unchanged_and_the_callers_arrays_are_untouched(robot):
    layer, backend, events = make(robot)
    command = within_limits(robot, layer.reset())
    before = [a.copy() for a in arrays(command)]
    # kp = 0 makes q a don't-care: the vendor's "no position loop" value passes as it is.
    torque = MotorCommand.torque(np.linspace(-3.0, 3.0, 16))
    torque.q[:] = 2.146e9  # PosStopF
    for _ in range(3):
        layer.step(command)
    layer.step(torque)
    for sent in backend.commands[:3]:
        for got, want in zip(arrays(sent), arrays(command), strict=True):
            np.testing.assert_array_equal(got, want)
    for got, want in zip(arrays(backend.commands[3]), arrays(torque), strict=True):
        np.testing.assert_array_equal(got, want)
    for got, want in zip(arrays(command), before, strict=True):
        np.testing.assert_array_equal(got, want)
    assert all(count == 0 for count in layer.clamp_counts.values())
    assert layer.power_limited_ticks == 0 and not layer.damping_latched
    assert events.seen == [] and layer.ticks == 4


def test_each_field_out_of_limits_is_clamped_counted_and_reported_once_a_second(robot):
    layer, backend, events = make(robot)
    command = within_limits(robot, layer.reset())
    bounds = layer.bounds
    command.q[2] = 0.0  # FL calf: above its upper limit (with kp > 0)
    command.dq[0] = 50.0  # over 21 rad/s
    command.kp[1] = 1000.0  # over tau_max / 0.087 rad
    command.kd[3] = -1.0  # negative
    command.tau[14] = 400.0  # the lead screw, over 250 N
    before = [a.copy() for a in arrays(command)]
    for _ in range(10):
        layer.step(command)
    sent = backend.commands[-1]
    assert sent.q[2] == bounds.q_upper[2] and sent.dq[0] == bounds.dq_max[0]
    assert sent.kp[1] == bounds.kp_max[1] and sent.kd[3] == 0.0
    assert sent.tau[14] == bounds.tau_max[14]
    untouched = np.ones(16, dtype=bool)
    untouched[[0, 1, 2, 3, 14]] = False
    np.testing.assert_array_equal(sent.q[untouched], command.q[untouched])
    for got, want in zip(arrays(command), before, strict=True):
        np.testing.assert_array_equal(got, want)  # the caller's arrays are never modified
    assert layer.clamp_counts == dict.fromkeys(FIELDS, 10)
    clamped = events.texts("safety: command clamped")
    assert sorted(e["field"] for e in clamped) == sorted(FIELDS)  # once each, not each tick
    assert next(e for e in clamped if e["field"] == "q")["joints"] == "FL_calf_joint"
    for _ in range(1000):  # past one second of robot time: each field is reported again
        layer.step(command)
    assert len(events.texts("safety: command clamped")) == 2 * len(FIELDS)
    assert layer.clamp_counts == dict.fromkeys(FIELDS, 1010)
    assert not layer.damping_latched


def test_a_command_over_the_power_limit_is_scaled_down_and_counted(robot):
    def spinning(state, command, dt):
        v = state.v.copy()
        v[6:18] = 10.0  # [rad/s] every leg joint
        return replace(state, v=v)

    q0 = robot.standing_configuration()
    backend = MockBackend(robot, q0, dt=DT, dynamics=spinning)
    layer, _, events = make(robot, backend, max_power=1000.0)
    layer.reset()
    command = MotorCommand.torque(np.r_[np.full(12, 20.0), np.zeros(4)])
    for _ in range(5):
        layer.step(command)
    # The first command saw the robot at rest (no power); then 12 x 20 N m x 10 rad/s.
    np.testing.assert_array_equal(backend.commands[0].tau, command.tau)
    scale = 1000.0 / (12 * 20.0 * 10.0)
    np.testing.assert_allclose(backend.commands[-1].tau[:12], 20.0 * scale)
    assert layer.power_limited_ticks == 4
    [event] = events.texts("safety: power limited")
    assert event["power"] == pytest.approx(2400.0) and not layer.damping_latched
    np.testing.assert_array_equal(command.tau[:12], 20.0)  # the caller's command unchanged


def test_a_nan_measurement_latches_damping_until_an_operator_reset_once_it_is_finite(robot):
    q0 = robot.standing_configuration()
    script = {"nan": False}

    def sometimes_nan(state, command, dt):
        q = q0.copy()
        if script["nan"]:
            q[9] = math.nan  # the FL calf encoder
        return replace(state, q=q)

    backend = MockBackend(robot, q0, dt=DT, dynamics=sometimes_nan)
    layer, _, events = make(robot, backend)
    command = within_limits(robot, layer.reset())
    layer.step(command)
    script["nan"] = True
    with pytest.raises(SensorError, match=r"joint_position\[2\] is nan"):
        layer.step(command)
    assert layer.damping_latched and "joint_position[2]" in layer.damping_reason
    assert layer.faults["non_finite"] == 1
    sent_before = len(backend.commands)
    for _ in range(3):  # commands keep coming: the motors get damping instead
        with pytest.raises((SensorError, BackendError)):
            layer.step(command)
    assert backend.damped == 3
    for sent in backend.commands[sent_before:]:
        assert_damping(sent)
    assert not layer.reset_damping()  # still NaN
    assert layer.damping_latched and events.texts("safety: damping reset refused")
    script["nan"] = False
    layer.damp()  # a finite reading comes in
    assert layer.reset_damping() and not layer.damping_latched and layer.damping_reason == ""
    layer.step(command)
    np.testing.assert_array_equal(backend.commands[-1].kp, command.kp)
    assert layer.faults["non_finite"] == 1  # the NaNs while latched are not new faults


class EmergencyStop(MockBackend):
    """Its measurements say the operator holds the emergency stop while ``held``."""

    held = False

    def reset(self) -> Measurement:
        return replace(super().reset(), operator_stop=self.held)

    def step(self, command: MotorCommand) -> Measurement:
        return replace(super().step(command), operator_stop=self.held)


def test_the_emergency_stop_latches_damping_until_released_and_reset(robot):
    backend = EmergencyStop(robot, robot.standing_configuration(), dt=DT)
    layer, _, events = make(robot, backend)
    command = within_limits(robot, layer.reset())
    layer.step(command)
    backend.held = True
    with pytest.raises(BackendError, match="emergency stop"):
        layer.step(command)  # sent, then the stop read: latched from here on
    assert layer.damping_latched and layer.faults["operator_stop"] == 1
    assert events.texts("safety: damping latched")[0]["cause"] == "operator_stop"
    sent = len(backend.commands)
    for _ in range(3):
        with pytest.raises(BackendError, match="damping latched"):
            layer.step(command)
    for damped in backend.commands[sent:]:
        assert_damping(damped)
    assert not layer.reset_damping()  # refused while the buttons are held
    assert events.texts("safety: damping reset refused")[0]["text_detail"] == (
        "the emergency stop is still held"
    )
    backend.held = False
    layer.damp()  # a reading without the stop comes in
    assert layer.reset_damping() and not layer.damping_latched
    layer.step(command)
    np.testing.assert_array_equal(backend.commands[-1].kp, command.kp)
    assert layer.faults["operator_stop"] == 1


def test_a_robot_started_with_the_stop_held_gets_nothing_but_damping(robot):
    backend = EmergencyStop(robot, robot.standing_configuration(), dt=DT)
    backend.held = True
    layer, _, _ = make(robot, backend)
    command = within_limits(robot, layer.reset())
    assert layer.damping_latched and layer.faults["operator_stop"] == 1
    with pytest.raises(BackendError, match="damping latched"):
        layer.step(command)
    assert len(backend.commands) == 1
    assert_damping(backend.commands[0])  # the first thing sent
    assert not layer.reset_damping()


def test_a_stop_pressed_while_damped_latches_even_once_released(robot):
    backend = EmergencyStop(robot, robot.standing_configuration(), dt=DT)
    layer, _, _ = make(robot, backend)
    command = within_limits(robot, layer.reset())
    backend.held = True
    layer.damp()  # e.g. the runner damping after some other fault: the stop is tapped
    backend.held = False
    layer.damp()
    assert layer.damping_latched and layer.faults["operator_stop"] == 1
    with pytest.raises(BackendError, match="damping latched"):
        layer.step(command)
    assert_damping(backend.commands[-1])
    assert layer.reset_damping()  # released: an explicit reset clears it


def test_the_backend_raising_a_sensor_error_latches_damping_and_is_re_raised(robot):
    error = SensorError("imu: no packet")
    backend = MockBackend(robot, robot.standing_configuration(), dt=DT, faults={2: error})
    layer, _, events = make(robot, backend)
    command = within_limits(robot, layer.reset())
    layer.step(command)
    layer.step(command)
    with pytest.raises(SensorError) as raised:
        layer.step(command)
    assert raised.value is error  # the runner's own fault handling sees it as it was
    assert layer.damping_latched and "imu: no packet" in layer.damping_reason
    assert layer.faults["sensor_error"] == 1
    [latched] = events.texts("safety: damping latched")
    assert latched["cause"] == "sensor_error"
    assert not layer.reset_damping()  # the backend's last call failed
    with pytest.raises(BackendError, match="damping latched"):
        layer.step(command)
    assert backend.damped == 1
    assert_damping(backend.commands[-1])
    assert layer.reset_damping()  # the damping step went through: the link is back
    layer.step(command)
    assert backend.commands[-1].kp[0] == 40.0


def test_under_the_runner_a_fault_damps_and_later_behaviours_fail_at_once(robot):
    backend = MockBackend(
        robot, robot.standing_configuration(), dt=DT, faults={5: BackendError("link lost")}
    )
    layer, _, _ = make(robot, backend)
    runner = Runner(layer, robot, config=RunnerConfig(damp_time=0.02))
    runner.reset()
    result = runner.run(Hold(robot, config=HoldConfig(duration=1.0)))
    assert result.fault is Fault.SENSOR and "link lost" in result.reason
    assert result.ticks == 5 and backend.damped == 20  # the runner's damp, through the layer
    assert layer.damping_latched
    again = runner.run(Hold(robot, config=HoldConfig(duration=1.0)))
    assert again.fault is Fault.SENSOR and again.ticks == 0
    assert "damping latched" in again.reason and "link lost" in again.reason
    for sent in backend.commands[5:]:
        assert_damping(sent)


def test_a_stale_measurement_for_stale_ticks_latches_damping(robot):
    backend = PacketLoss(robot, robot.standing_configuration(), dt=DT)
    layer, _, _ = make(robot, backend, stale_ticks=5)
    command = within_limits(robot, layer.reset())
    layer.step(command)
    backend.lost = True
    for _ in range(4):  # fewer than stale_ticks: passed on as they are
        assert layer.step(command).time == pytest.approx(DT)
    assert not layer.damping_latched
    with pytest.raises(BackendError, match="stale"):
        layer.step(command)
    assert layer.damping_latched and layer.faults["stale"] == 1
    with pytest.raises(BackendError, match="damping latched"):
        layer.step(command)
    assert_damping(backend.commands[-1])
    assert not layer.reset_damping()  # still no new packet
    layer.reset()  # a reset re-arms the layer but does not clear the latch
    assert layer.damping_latched and "stale" in layer.damping_reason
    backend.lost = False
    layer.damp()
    assert layer.reset_damping()


def test_the_watchdog_latches_after_max_missed_ticks_late_periods_but_not_one(robot):
    clock = Clock(DT)
    layer, backend, _ = make(robot, clock=clock, max_missed_ticks=3)
    assert layer.deadline == pytest.approx(1.5 * DT)
    command = within_limits(robot, layer.reset())
    for period in (DT, DT, 5 * DT, DT, DT):  # a single late tick
        clock.period = period
        layer.step(command)
    assert layer.missed_deadlines == 1 and not layer.damping_latched
    clock.period = 2 * DT
    for _ in range(3):  # max_missed_ticks late in a row: tolerated
        layer.step(command)
    assert not layer.damping_latched and backend.damped == 0
    with pytest.raises(BackendError, match="watchdog"):
        layer.step(command)  # one more: this tick already sends damping
    assert layer.damping_latched and layer.faults["watchdog"] == 1
    assert backend.damped == 1 and layer.missed_deadlines == 5
    assert_damping(backend.commands[-1])
    assert layer.reset_damping()  # nothing persists: the watchdog restarts
    clock.period = DT
    layer.step(command)
    assert backend.commands[-1].kp[0] == 40.0


@pytest.mark.parametrize("fault", ["nan", "sensor_error", "stale", "watchdog"])
def test_no_torque_spike_after_a_latch_the_motors_only_get_damping(robot, fault):
    q0 = robot.standing_configuration()
    script = {"bad": False}

    def maybe_nan(state, command, dt):
        q = q0.copy()
        q[7] = math.nan if script["bad"] and fault == "nan" else q[7]
        return replace(state, q=q)

    faults = {3: SensorError("encoder")} if fault == "sensor_error" else None
    backend = PacketLoss(robot, q0, dt=DT, dynamics=maybe_nan, faults=faults)
    clock = Clock(DT)
    layer, _, _ = make(robot, backend, clock=clock, stale_ticks=2, max_missed_ticks=0)
    command = within_limits(robot, layer.reset())
    command.tau[:] = 30.0  # a big command keeps coming all along
    command.kp[:] = 300.0
    for tick in range(12):
        if tick == 3:
            script["bad"] = True
            backend.lost = fault == "stale"
            clock.period = 10 * DT if fault == "watchdog" else DT
        latched = layer.damping_latched
        sent = len(backend.commands)
        with contextlib.suppress(SensorError, BackendError):
            layer.step(command)
        if latched:
            assert backend.damped >= 1
            for new in backend.commands[sent:]:
                assert_damping(new)
    assert layer.damping_latched


def test_nothing_reaches_the_motors_before_a_valid_first_state(robot):
    q0 = robot.standing_configuration()
    layer, backend, _ = make(robot)
    command = MotorCommand.zeros(16)
    with pytest.raises(BackendError, match="before reset"):
        layer.step(command)
    assert backend.commands == []
    bad = q0.copy()
    bad[8] = math.inf
    layer_bad, backend_bad, _ = make(robot, MockBackend(robot, bad, dt=DT))
    with pytest.raises(SensorError, match=r"reset: measurement joint_position\[1\] is inf"):
        layer_bad.reset()
    with pytest.raises(BackendError, match="before reset"):
        layer_bad.step(command)
    assert backend_bad.commands == []


def test_a_non_finite_or_misshaped_command_is_refused_without_a_latch(robot):
    layer, backend, _ = make(robot)
    command = within_limits(robot, layer.reset())
    command.tau[3] = math.nan
    with pytest.raises(BackendError, match=r"tau\[3\] is nan"):
        layer.step(command)
    short = MotorCommand.zeros(15)
    with pytest.raises(BackendError, match=r"q must have 16 entries"):
        layer.step(short)
    assert backend.commands == [] and layer.faults["bad_command"] == 2
    assert not layer.damping_latched


def test_forwards_dt_camera_close_damp_and_other_attributes(robot):
    layer, backend, _ = make(robot)
    assert layer.dt == DT and layer.depth_camera is None and layer.inner is backend
    assert layer.commands is backend.commands  # a MockBackend-only attribute
    with pytest.raises(AttributeError):
        layer.no_such_attribute  # noqa: B018
    layer.reset()
    layer.damp()
    assert backend.damped == 1 and not layer.damping_latched
    with layer:
        pass
    assert backend.closed


class _Stub(Backend):
    """The cheapest backend: a still robot whose time advances (to time the layer alone)."""

    def __init__(self, n: int) -> None:
        self.dt, self.t = DT, 0.0
        z = np.zeros
        self.imu = ImuReading(np.array([0.0, 0.0, 0.0, 1.0]), z(3), np.array([0.0, 0.0, 9.81]))
        self.parts = (np.linspace(-1.0, -0.5, n), z(n), z(n))

    def reset(self) -> Measurement:
        self.t = 0.0
        return Measurement(0.0, *self.parts, self.imu, np.zeros(4))

    def step(self, command: MotorCommand) -> Measurement:
        self.t += DT
        return Measurement(self.t, *self.parts, self.imu, np.zeros(4))

    def damp(self) -> Measurement:
        return self.step(MotorCommand.zeros(self.parts[0].size))


def _compare(inner, layer, command: MotorCommand, steps: int, repeats: int = 7):
    """[s] best mean step time of ``inner`` alone and through ``layer``, measured in turns
    (so that a busy machine slows both alike); MockBackend's records cleared in between."""
    best = {id(inner): math.inf, id(layer): math.inf}
    for _ in range(repeats):
        for backend in (inner, layer):
            recorded = getattr(inner, "commands", None)
            if recorded is not None:
                recorded.clear()
            start = time.perf_counter()
            for _ in range(steps):
                backend.step(command)
            elapsed = (time.perf_counter() - start) / steps
            best[id(backend)] = min(best[id(backend)], elapsed)
    return best[id(inner)], best[id(layer)]


def test_cost_per_step(robot):
    """Prints what the layer adds to a step (never asserted: machines differ)."""
    stub = _Stub(16)
    layer = SafetyLayer(stub, robot, SafetyLimits(deadline=math.inf))
    command = within_limits(robot, layer.reset())
    command.q[:] = np.clip(command.q, layer.bounds.q_lower, layer.bounds.q_upper)
    torque = MotorCommand.torque(np.ones(16))  # q = 0 is out of the calf's range, kp = 0
    clamping = replace(command, kp=np.full(16, 1000.0))  # clamped every tick
    cases = {"within limits": command, "torque mode (q out of range, kp = 0)": torque}
    cases["clamping every tick"] = clamping
    us = 1e6
    lines = []
    for name, case in cases.items():
        alone, wrapped = _compare(stub, layer, case, 5000)
        lines.append(f"  {name}: +{(wrapped - alone) * us:.1f} us (stub alone {alone * us:.1f} us)")
    assert not layer.damping_latched and layer.clamp_counts["q"] == 0
    assert layer.clamp_counts["kp"] > 0
    mock = MockBackend(robot, robot.standing_configuration(), dt=DT)
    mock_layer = SafetyLayer(mock, robot, SafetyLimits(deadline=math.inf))
    mock_command = within_limits(robot, mock_layer.reset())
    alone, wrapped = _compare(mock, mock_layer, mock_command, 1000)
    lines.append(
        f"  over MockBackend, within limits: +{(wrapped - alone) * us:.1f} us "
        f"({alone * us:.1f} -> {wrapped * us:.1f} us)"
    )
    print("\nsafety layer cost per step:\n" + "\n".join(lines))
