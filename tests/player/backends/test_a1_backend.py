"""The A1 backend over loopback UDP: conversions, rejects and counters against a scripted
robot socket; standing and walking on the estimator and link loss under the safety layer
against the MuJoCo emulator (a thread); the ``emulate`` command in a subprocess.

Every datagram goes to 127.0.0.1; nothing here ever sends to the A1's address.
"""

import math
import re
import socket
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from models import RobotModel, default_column
from models.robot_description import FOOT_RADIUS
from models.robot_model import base_roll_pitch
from player.backends.a1 import (
    A1_ADDRESS,
    LINK_REJECTS,
    TICK_WRAP,
    A1Backend,
    A1BackendConfig,
    check_robot_address,
)
from player.backends.a1_codec import (
    LOWLEVEL,
    MODEL_LEG_TO_SDK_MOTOR,
    MOTOR_MODE_SERVO,
    LowCmd,
    LowState,
    decode_low_cmd,
    encode_low_cmd,
    encode_low_state,
)
from player.backends.a1_emulator import A1Emulator, EmulatorConfig
from player.backends.a1_remote import EMERGENCY_STOP_BUTTONS
from player.backends.arm_bus import EmulatorArmBus, LoopbackArmBus, check_loopback
from player.backends.base import DAMPING
from player.backends.safety_layer import SafetyLayer
from player.backends.safety_limits import SafetyLimits
from player.behaviours import Damp, DampConfig, Hold, StandUp, WalkTo
from player.behaviours.hold import HOLD_GAINS, HoldConfig
from player.estimation import EstimatedStateSource, StartPose
from player.exceptions import BackendError, SensorError
from player.locomotion import LocomotionStack
from player.messages import MotorCommand, RobotState
from player.runner import Runner

LEGS = list(MODEL_LEG_TO_SDK_MOTOR)
PERIOD = 1000  # robot ticks [us] per 1 ms period


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


# ------------------------------------------------------------ a scripted robot socket
class FakeRobot:
    """The robot's end of the link, scripted by the test: sends crafted packets, collects
    the commands it receives."""

    def __init__(self) -> None:
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.setblocking(False)
        self.port = self.socket.getsockname()[1]
        self.backend_address: tuple[str, int] | None = None

    def send(self, packet: bytes) -> None:
        self.socket.sendto(packet, self.backend_address)

    def received(self) -> list[bytes]:
        packets = []
        while True:
            try:
                packets.append(self.socket.recv(4096))
            except BlockingIOError:
                return packets

    def close(self) -> None:
        self.socket.close()


def low_state(tick: int, **fields) -> LowState:
    """A level-flag 0xff state at ``tick`` with the given fields (the rest zero)."""
    return replace(LowState.zeros(), tick=tick % TICK_WRAP, **fields)


def scripted_config(fake: FakeRobot, **changes) -> A1BackendConfig:
    """The backend's config facing the scripted robot ``fake`` (short timeouts)."""
    fields = dict(
        robot_address="127.0.0.1",
        robot_port=fake.port,
        local_port=0,
        receive_timeout=0.01,
        reset_timeout=0.1,
    )
    return A1BackendConfig(**(fields | changes))


@pytest.fixture
def link(robot):
    """A backend (with an in-process arm) facing a scripted robot socket."""
    fake, arm = FakeRobot(), LoopbackArmBus()
    backend = A1Backend(robot, arm, scripted_config(fake))
    fake.backend_address = backend.local_address
    arm.publish(np.full(4, 0.1), np.full(4, 0.2), np.full(4, 0.3))
    yield backend, fake, arm
    backend.close()
    fake.close()


def started(link, tick: int = 5 * PERIOD):
    backend, fake, arm = link
    fake.send(encode_low_state(low_state(tick)))
    return backend.reset()


# ------------------------------------------------------------------------- addresses
@pytest.mark.parametrize("address", ["127.0.0.1", "127.4.5.6", A1_ADDRESS])
def test_loopback_and_the_a1_are_accepted(address):
    assert check_robot_address(address) == address


@pytest.mark.parametrize(
    "address", ["192.168.123.11", "192.168.1.10", "10.0.0.1", "8.8.8.8", "::1", "localhost"]
)
def test_any_other_robot_address_is_refused_by_name(address, robot):
    with pytest.raises(ValueError, match=re.escape(address)):
        check_robot_address(address)
    with pytest.raises(ValueError, match=re.escape(address)):
        A1Backend(robot, LoopbackArmBus(), A1BackendConfig(robot_address=address, local_port=0))
    with pytest.raises(ValueError, match=re.escape(address)):
        check_loopback(address)


def test_the_emulator_arm_bus_is_loopback_only():
    with pytest.raises(ValueError, match="192.168.123.10"):
        EmulatorArmBus((A1_ADDRESS, 8007))


# --------------------------------------------------------------- nothing before a state
def test_nothing_is_sent_before_the_first_valid_state(link, robot):
    backend, fake, arm = link
    n = len(robot.actuated_joint_names)
    with pytest.raises(BackendError, match="before reset.*nothing is sent"):
        backend.step(MotorCommand.zeros(n))
    with pytest.raises(BackendError, match="before reset.*nothing is sent"):
        backend.damp()
    with pytest.raises(BackendError, match="no valid LowState.*nothing was sent"):
        backend.reset()
    bad = bytearray(encode_low_state(low_state(PERIOD)))
    bad[100] ^= 0xFF
    fake.send(bytes(bad))
    with pytest.raises(BackendError, match="rejected crc 1.*nothing was sent"):
        backend.reset()
    assert fake.received() == [] and arm.sent == 0 and backend.link.sent == 0

    fake.send(encode_low_state(low_state(2 * PERIOD)))
    measurement = backend.reset()
    assert measurement.time == 0.0 and measurement.true_state is None
    assert fake.received() == [] and arm.sent == 0 and arm.requests == 1  # after the state

    command = MotorCommand.zeros(n)
    for k, name in enumerate(("q", "dq", "kp", "kd", "tau")):
        getattr(command, name)[:] = np.arange(n) + 100 * k
    fake.send(encode_low_state(low_state(3 * PERIOD)))
    backend.step(command)
    (packet,) = fake.received()
    cmd = decode_low_cmd(packet)
    assert cmd.level_flag == LOWLEVEL
    assert np.all(cmd.mode[LEGS] == MOTOR_MODE_SERVO) and np.all(cmd.mode[12:] == 0)
    for k, name in enumerate(("q", "dq", "kp", "kd", "tau")):
        sent = getattr(cmd, name)
        np.testing.assert_array_equal(sent[LEGS], np.arange(12) + 100 * k)  # model order
        assert np.all(sent[12:] == 0.0)
    np.testing.assert_array_equal(arm.command(), np.arange(12, 16) + 100 * np.arange(5)[:, None])
    assert backend.link.sent == 1 and arm.sent == 1


def test_closing_sends_damping_last_and_nothing_if_the_robot_was_never_heard(link, robot):
    backend, fake, _ = link
    backend.close()  # never reset: nothing may be sent
    assert fake.received() == []


def test_the_last_command_before_closing_is_pure_damping(link, robot):
    backend, fake, _ = link
    started(link)
    fake.send(encode_low_state(low_state(6 * PERIOD)))
    backend.close()
    (packet,) = fake.received()
    last = decode_low_cmd(packet)
    assert np.all(last.kp == 0.0) and np.all(last.tau == 0.0) and np.all(last.dq == 0.0)
    assert np.all(last.kd[LEGS] > 0.0)


def test_a_bad_command_is_refused_and_nothing_sent(link, robot):
    backend, fake, _ = link
    started(link)
    n = len(robot.actuated_joint_names)
    bad = MotorCommand.zeros(n)
    bad.kd[3] = math.nan
    with pytest.raises(BackendError, match=r"kd\[3\] is nan.*nothing sent"):
        backend.step(bad)
    bad.kd[3], bad.tau[14] = 0.0, 1e39  # finite in float64, inf in float32
    with pytest.raises(BackendError, match=r"tau\[14\] is 1e\+39"):
        backend.step(bad)
    with pytest.raises(BackendError, match=r"q must have 16 entries, got shape \(12,\)"):
        backend.step(MotorCommand.zeros(12))
    assert fake.received() == [] and backend.link.sent == 0


# ------------------------------------------------------------------------ conversions
def test_a_state_becomes_a_measurement_in_model_order_and_si_units(link):
    backend, fake, _ = link
    start = TICK_WRAP - PERIOD // 2  # the robot's u32 clock wraps during the next period
    started(link, start)
    q = np.arange(20) * 0.01
    w, x, y, z = 0.9, 0.1, -0.2, 0.3
    state = low_state(
        start + PERIOD,
        q=q,
        dq=q + 1.0,
        tau_est=q + 2.0,
        imu_quaternion=np.array([w, x, y, z]),
        imu_gyroscope=np.array([0.1, 0.2, 0.3]),
        imu_accelerometer=np.array([0.0, 0.5, 9.8]),
        foot_force=np.array([10, 20, 30, 40], np.int16),  # FR, FL, RR, RL
    )
    fake.send(encode_low_state(state))
    m = backend.step(MotorCommand.zeros(16))
    assert m.time == pytest.approx(0.001)  # across the wrap
    np.testing.assert_allclose(m.joint_position[:12], q[LEGS], atol=1e-7)
    assert m.joint_position[0] == pytest.approx(0.03)  # FL hip is the SDK's slot 3
    np.testing.assert_allclose(m.joint_velocity[:12], q[LEGS] + 1.0, atol=1e-6)
    np.testing.assert_allclose(m.joint_torque[:12], q[LEGS] + 2.0, atol=1e-6)
    np.testing.assert_allclose(m.joint_position[12:], 0.1)  # the arm bus's reading
    np.testing.assert_allclose(m.joint_torque[12:], 0.3)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    np.testing.assert_allclose(m.imu.orientation, np.array([x, y, z, w]) / norm, atol=1e-7)
    np.testing.assert_allclose(m.imu.angular_velocity, [0.1, 0.2, 0.3], atol=1e-7)
    np.testing.assert_allclose(m.foot_force, [20.0, 10.0, 40.0, 30.0])  # FL, FR, RL, RR [N]
    assert m.foot_force.dtype == np.float64 and m.true_state is None


def test_a_non_finite_reading_is_a_sensor_error_by_name(link):
    backend, fake, _ = link
    started(link, PERIOD)
    gyro = np.array([0.0, math.nan, 0.0])
    fake.send(encode_low_state(low_state(2 * PERIOD, imu_gyroscope=gyro)))
    with pytest.raises(SensorError, match=r"imu.angular_velocity\[1\] is nan"):
        backend.step(MotorCommand.zeros(16))


def test_an_arm_reading_that_stops_advancing_is_a_sensor_error_and_latches_damping(robot):
    """The legs' states keep coming, but the arm bus repeats its numbered reply: after
    ``arm_stale_steps`` steps the backend raises naming the arm bus, and the safety layer
    above it latches damping; an unnumbered bus (sequence 0) is not judged."""
    fake, arm = FakeRobot(), LoopbackArmBus()
    config = scripted_config(fake, arm_stale_steps=3)
    reading = (np.zeros(4), np.zeros(4), np.zeros(4))
    with A1Backend(robot, arm, config) as backend:
        fake.backend_address = backend.local_address
        layer = SafetyLayer(backend, robot, SafetyLimits(deadline=math.inf))
        arm.publish(*reading, sequence=7)
        fake.send(encode_low_state(low_state(PERIOD)))
        layer.reset()
        tick = PERIOD
        for sequence in (8, 9):  # advancing: fine
            arm.publish(*reading, sequence=sequence)
            tick += PERIOD
            fake.send(encode_low_state(low_state(tick)))
            layer.step(MotorCommand.zeros(16))
        for n in (1, 2):  # reply 9 again, twice: counted, still running
            tick += PERIOD
            fake.send(encode_low_state(low_state(tick)))
            layer.step(MotorCommand.zeros(16))
            assert backend.link.arm_stale == n
        tick += PERIOD
        fake.send(encode_low_state(low_state(tick)))
        with pytest.raises(SensorError, match=r"arm bus \(LoopbackArmBus\).*3 steps.*reply 9"):
            layer.step(MotorCommand.zeros(16))
        assert layer.damping_latched
        assert layer.faults["sensor_error"] == 1
    fake.close()
    fake, arm = FakeRobot(), LoopbackArmBus()
    with A1Backend(robot, arm, replace(config, robot_port=fake.port)) as backend:
        fake.backend_address = backend.local_address
        arm.publish(*reading)  # unnumbered
        fake.send(encode_low_state(low_state(PERIOD)))
        backend.reset()
        for k in range(2, 8):
            fake.send(encode_low_state(low_state(k * PERIOD)))
            backend.step(MotorCommand.zeros(16))
        assert backend.link.arm_stale == 0
    fake.close()


def test_damp_sends_pure_damping(link):
    backend, fake, arm = link
    started(link, PERIOD)
    fake.send(encode_low_state(low_state(2 * PERIOD)))
    backend.damp()
    cmd = decode_low_cmd(fake.received()[0])
    for name in ("q", "dq", "kp", "tau"):
        assert np.all(getattr(cmd, name) == 0.0), name
    np.testing.assert_allclose(cmd.kd[LEGS], DAMPING)
    assert np.all(cmd.mode[LEGS] == MOTOR_MODE_SERVO)
    q, dq, kp, kd, tau = arm.command()
    assert not (q.any() or dq.any() or kp.any() or tau.any())
    np.testing.assert_allclose(kd, DAMPING)


# ----------------------------------------------------------------- rejects, counters
def test_each_bad_packet_is_rejected_and_counted(link):
    backend, fake, _ = link
    started(link, PERIOD)
    command = MotorCommand.zeros(16)
    good = encode_low_state(low_state(2 * PERIOD))
    bad_crc = bytearray(good)
    bad_crc[500] ^= 0x01
    foreign = FakeRobot()  # the robot's address, another port
    foreign.backend_address = backend.local_address
    try:
        fake.send(bytes(bad_crc))
        fake.send(good[:-1])
        fake.send(good + b"\0")
        fake.send(encode_low_state(replace(low_state(2 * PERIOD), level_flag=0x00)))
        foreign.send(good)
        stale = backend.step(command)
    finally:
        foreign.close()
    assert stale.time == 0.0  # no new packet: the last measurement again
    link_ = backend.link
    assert link_.rejected == {
        "length": 2,
        "crc": 1,
        "level_flag": 1,
        "foreign_sender": 1,
        "out_of_order": 0,
    }
    assert set(link_.rejected) == set(LINK_REJECTS)
    assert backend.packet_rejects.total == 4 and link_.timeouts == 1

    # reordered: an older tick after a newer one is refused
    fake.send(encode_low_state(low_state(2 * PERIOD)))
    fake.send(encode_low_state(low_state(3 * PERIOD // 2)))
    assert backend.step(command).time == pytest.approx(0.001)
    assert link_.rejected["out_of_order"] == 1 and link_.missed_states == 0
    # delayed past its period: it comes after a newer one was taken, and is refused
    fake.send(encode_low_state(low_state(3 * PERIOD // 2)))
    assert backend.step(command).time == pytest.approx(0.001)
    assert link_.rejected["out_of_order"] == 2 and link_.timeouts == 2
    # the same state again is no news
    fake.send(encode_low_state(low_state(2 * PERIOD)))
    assert backend.step(command).time == pytest.approx(0.001)
    assert link_.duplicates == 1 and link_.timeouts == 3
    # dropped: the robot's clock jumped three periods (two states never came)
    fake.send(encode_low_state(low_state(5 * PERIOD)))
    assert backend.step(command).time == pytest.approx(0.004)
    assert link_.missed_states == 2
    # two fresh ones in one drain: the newest wins (and the one skipped is a missed state)
    fake.send(encode_low_state(low_state(6 * PERIOD)))
    fake.send(encode_low_state(low_state(7 * PERIOD)))
    assert backend.step(command).time == pytest.approx(0.006)
    assert link_.superseded == 1 and link_.missed_states == 3
    assert link_.sent == 6 and link_.accepted == 4  # reset + three fresh steps
    assert link_.received == 13


# ------------------------------------------------------------------ the MuJoCo emulator
def connect(robot, emulator: A1Emulator, **config) -> A1Backend:
    """A backend on ``emulator`` (its arm over the emulator's arm message), the emulator
    serving in a thread."""
    host, port = emulator.address
    settings = {"receive_timeout": 1.0, "reset_timeout": 5.0, **config}
    backend = A1Backend(
        robot,
        EmulatorArmBus((host, port)),
        A1BackendConfig(robot_address=host, robot_port=port, local_port=0, **settings),
    )
    emulator.stream_to(backend.local_address)
    emulator.start(max_seconds=600.0)
    return backend


@pytest.fixture(scope="module")
def walk(robot):
    """One episode: stand 0.5 s, then walk 0.1 m, on the estimator, through the safety layer
    and the A1 backend, against the emulator (the same stack as on the simulator)."""
    column = default_column()
    x, y, yaw = column.robot_start
    plate = column.trays[0].height
    goal = np.array([x + 0.1, y])
    with A1Emulator(column, robot, EmulatorConfig(port=0)) as emulator:
        backend = connect(robot, emulator)
        layer = SafetyLayer(backend, robot, SafetyLimits(deadline=math.inf))
        with layer:
            source = EstimatedStateSource(robot, StartPose(x, y, yaw, plate))
            stack = LocomotionStack.create(column, robot, 0, layer.dt)
            runner = Runner(
                layer,
                robot,
                source,
                on_tick=lambda _s, _c: np.copyto(source.plan.stance, stack.walker.stance),
            )
            runner.reset()
            motors = [robot.joint_q_index(n) for n in robot.actuated_joint_names]
            q_start = runner.state.q[motors]
            held = runner.run(Hold(robot, config=HoldConfig(duration=0.5)))
            walked = runner.run(WalkTo(stack, goal, time_budget=20.0))
            yield {
                "held": held,
                "walked": walked,
                "goal": goal,
                "truth": emulator.sim.true_state().q.copy(),
                "estimate": runner.state.q.copy(),
                "measured": runner.measurement,
                "q_start": q_start,
                "link": backend.link,
                "emulator": emulator.counters,
                "layer": layer,
                "error": emulator.error,
            }


@pytest.mark.slow
def test_the_robot_stands_and_walks_on_the_estimator_through_the_link(walk):
    assert walk["error"] is None
    assert walk["held"].ok, walk["held"].reason
    assert walk["walked"].ok, walk["walked"].reason
    assert walk["walked"].ticks > 1000  # a real walk: several steps
    truth, goal = walk["truth"], walk["goal"]
    assert math.hypot(*(truth[:2] - goal)) < 0.03  # judged on the simulator's truth
    assert math.hypot(*(walk["estimate"][:2] - goal)) < 0.03
    assert walk["layer"].faults["stale"] == 0 and not walk["layer"].damping_latched


@pytest.mark.slow
def test_every_period_of_the_walk_crossed_the_link_once(walk):
    link, emulator = walk["link"], walk["emulator"]
    ticks = walk["held"].ticks + walk["walked"].ticks
    assert link.sent == ticks == emulator.commands == emulator.arm_commands
    assert link.accepted == ticks + 1  # and the first state, streamed before any command
    assert link.timeouts == link.missed_states == link.superseded == 0
    assert not any(link.rejected.values()) and not any(emulator.rejected.values())
    assert walk["measured"].time == pytest.approx(ticks * 0.001)


@pytest.mark.slow
def test_the_arm_follows_its_command_through_the_emulator(walk, robot):
    # Hold and the walk's controller keep the arm at its starting posture: its joints
    # are measured back from the emulator's arm message, not assumed
    arm = walk["measured"].joint_position[12:]
    np.testing.assert_allclose(arm, walk["q_start"][12:], atol=0.05)


@pytest.fixture(scope="module")
def link_loss(robot):
    """One episode: stand, lose the link for 30 periods, get it back, reset the latch."""
    events: list[str] = []
    with A1Emulator(default_column(), robot, EmulatorConfig(port=0)) as emulator:
        backend = connect(robot, emulator, receive_timeout=0.005)
        limits = SafetyLimits(deadline=math.inf)
        layer = SafetyLayer(
            backend, robot, limits, on_event=lambda _t, text, **_: events.append(text)
        )
        with layer:
            layer.reset()
            q0 = robot.standing_configuration()  # the joints of the emulator's keyframe
            standing = RobotState(0.0, q0, np.zeros(robot.nv))
            hold = Hold(robot, q0)
            hold.start(standing, layer.dt)
            command = hold.tick(standing)
            for _ in range(200):
                layer.step(command)
            served_before = emulator.counters.commands
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # to the emulator
                bad = bytearray(encode_low_cmd(LowCmd.zeros()))
                bad[50] ^= 0x01
                probe.sendto(bytes(bad), emulator.address)
                probe.sendto(b"junk", emulator.address)
                deadline = time.monotonic() + 5.0
                while sum(emulator.counters.rejected.values()) < 2:
                    assert time.monotonic() < deadline, "the emulator did not read the probe"
                    time.sleep(0.001)
            emulator_rejects = dict(emulator.counters.rejected)
            served_bad = emulator.counters.commands - served_before
            before = layer.last_measurement.time
            emulator.link_up = False
            errors = []
            for _ in range(30):
                try:
                    layer.step(command)
                except BackendError as error:
                    errors.append(str(error))
            refused_while_down = layer.reset_damping()
            timeouts_down = backend.link.timeouts
            emulator.link_up = True
            commands_before = emulator.counters.commands
            with pytest.raises(BackendError, match="damping latched"):
                layer.step(command)  # latched: the motors get damping, not the command
            damped = emulator.applied
            served = emulator.counters.commands - commands_before
            fresh = layer.damp()
            cleared = layer.reset_damping()
            after = layer.step(command)
            yield {
                "emulator_rejects": emulator_rejects,
                "served_bad": served_bad,
                "before": before,
                "errors": errors,
                "refused_while_down": refused_while_down,
                "timeouts_down": timeouts_down,
                "dropped": emulator.counters.dropped,
                "damped": damped,
                "served": served,
                "fresh": fresh,
                "cleared": cleared,
                "after": after,
                "layer": layer,
                "events": events,
                "stale_ticks": limits.stale_ticks,
            }


@pytest.mark.slow
def test_link_loss_goes_stale_and_latches_damping(link_loss):
    stale_ticks = link_loss["stale_ticks"]
    assert link_loss["timeouts_down"] == 30
    assert link_loss["dropped"] >= 2 * 30  # the arm's message and the LowCmd, each period
    errors = link_loss["errors"]
    assert len(errors) == 30 - stale_ticks + 1  # the latch, then every step after it
    assert "stale measurement" in errors[0] and "has not advanced for 20 ticks" in errors[0]
    assert all("damping latched" in e for e in errors[1:])
    assert link_loss["layer"].faults["stale"] == 1
    assert "safety: damping latched" in link_loss["events"]


@pytest.mark.slow
def test_the_emulator_refuses_a_bad_command_without_stepping(link_loss):
    assert link_loss["served_bad"] == 0
    assert link_loss["emulator_rejects"] == {
        "length": 0,
        "crc": 1,
        "level_flag": 0,
        "foreign_sender": 0,
        "unknown": 1,
    }


@pytest.mark.slow
def test_the_latch_clears_only_on_reset_after_the_link_is_back(link_loss, robot):
    assert link_loss["refused_while_down"] is False  # the cause (stale) persisted
    assert link_loss["served"] == 1  # the link is back: the latched step went through...
    damped = link_loss["damped"]  # ...as pure damping
    assert not (damped.kp.any() or damped.dq.any() or damped.tau.any())
    np.testing.assert_allclose(damped.kd, DAMPING)
    assert link_loss["fresh"].time > link_loss["before"]
    assert link_loss["cleared"] is True
    assert link_loss["after"].time > link_loss["fresh"].time
    assert not link_loss["layer"].damping_latched


# -------------------------------------------------------------------------- pacing
class FakeClock:
    """A wall clock that moves only when slept on, spun on (a tick per read), or told."""

    def __init__(self) -> None:
        self.now, self.slept = 100.0, []

    def __call__(self) -> float:
        self.now += 1e-5  # a spin's read takes 10 us
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def test_pacing_sends_on_the_grid_and_restarts_it_after_a_late_step(robot):
    clock = FakeClock()
    config = A1BackendConfig(robot_address="127.0.0.1", local_port=0, pace=True)
    with A1Backend(robot, LoopbackArmBus(), config, clock=clock, sleep=clock.sleep) as backend:
        sends = []
        for work in (0.0, 0.0003, 0.0008, 0.0002, 0.0030, 0.0001):  # controller time [s]
            clock.now += work
            backend._wait_for_slot()
            sends.append(clock.now)
    gaps = np.diff(sends)
    # on the 1 ms grid (to a spin's read) while the work fits; the 3 ms one is late: counted,
    # and the grid restarts from it; the next send is one period after it
    np.testing.assert_allclose(gaps[[0, 1, 2, 4]], 1e-3, atol=2e-5)
    assert gaps[3] == pytest.approx(0.0030, abs=2e-5)
    assert backend.link.late_sends == 1
    assert all(s <= 1e-3 for s in clock.slept)  # it slept, then spun the last 0.2 ms


@pytest.mark.slow
def test_a_paced_backend_sends_no_faster_than_the_grid_over_the_emulator(robot):
    """With ``pace`` (the A1's default; off for loopback) the commands leave at the
    robot's rate, not as fast as the controller and the lockstep emulator allow (a loaded
    machine can only make it slower: the bound is one way)."""
    with A1Emulator(default_column(), robot, EmulatorConfig(port=0)) as emulator:
        backend = connect(robot, emulator)
        assert backend.pace is False  # loopback: the emulator's own lockstep
        backend.pace = True
        with backend:
            first = backend.reset()
            command = MotorCommand.zeros(16)
            command.kd[:] = DAMPING
            sent = []
            for _ in range(300):
                backend.step(command)
                sent.append(time.perf_counter())
    assert first is not None
    # 299 sends 1 ms apart at least, less the jitter of two replies; unpaced, these
    # round trips take 0.6-0.9 ms each on this machine
    assert sent[-1] - sent[0] >= 0.299 - 0.002
    # auto: on for the A1 (made, never reset: nothing is sent to it)
    config = A1BackendConfig(robot_address=A1_ADDRESS, local_port=0)
    with A1Backend(robot, LoopbackArmBus(), config) as robot_side:
        assert robot_side.pace is True


# --------------------------------------------------------------------- standing up
def lying_configuration(robot, column) -> np.ndarray:
    """The robot on tray 0 at the column's start, legs folded under the trunk (thigh 1.25,
    calf -2.6 rad), its lowest foot sphere on the plate: how it lies when powered on."""
    x, y, yaw = column.robot_start
    q = robot.standing_configuration(x, y, yaw, column.trays[0].height)
    for leg in ("FL", "FR", "RL", "RR"):
        q[robot.joint_q_index(f"{leg}_thigh_joint")] = 1.25
        q[robot.joint_q_index(f"{leg}_calf_joint")] = -2.6
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    lowest = min(data.oMf[robot.frame_id(f)].translation[2] for f in robot.foot_frames)
    q[2] += column.trays[0].height - lowest + FOOT_RADIUS
    return q


@pytest.mark.slow
def test_the_robot_stands_up_from_lying_through_the_link_without_a_spike(robot):
    """From lying, on the estimator, through the layer and the link: the gains ramp from
    the measured posture, so no command is clamped or power-limited, and the robot ends
    standing at the stance's height (judged on the emulator's truth)."""
    column = default_column()
    q_lying = lying_configuration(robot, column)
    with A1Emulator(column, robot, EmulatorConfig(port=0)) as emulator:
        emulator.place(q_lying)
        backend = connect(robot, emulator)
        layer = SafetyLayer(backend, robot, SafetyLimits(deadline=math.inf))
        with layer:
            x, y, yaw = column.robot_start
            plate = column.trays[0].height
            source = EstimatedStateSource(robot, StartPose(x, y, yaw, plate))
            rates: list[float] = []
            runner = Runner(
                layer, robot, source, on_tick=lambda s, _c: rates.append(np.abs(s.v[6:]))
            )
            runner.reset()
            # powered on: the motors damped, the robot settles into its lying posture
            settled = runner.run(Damp(16, DampConfig(duration=1.0)))
            rates.clear()
            bounds = layer.bounds.q_lower, layer.bounds.q_upper
            stood = runner.run(StandUp(robot, bounds=bounds))
            clamped = dict(layer.clamp_counts)
            power_limited = layer.power_limited_ticks
            held = runner.run(Hold(robot, config=HoldConfig(duration=0.5)))
            truth = emulator.sim.true_state().q.copy()
    assert emulator.error is None
    assert settled.ok, settled.reason
    assert stood.ok, stood.reason
    assert held.ok, held.reason
    stance = robot.standing_configuration(x, y, yaw, plate)
    assert truth[2] == pytest.approx(stance[2], abs=0.02)  # up from ~0.1 m lower
    assert q_lying[2] < stance[2] - 0.08
    roll, pitch = base_roll_pitch(truth)
    assert abs(roll) < 0.05 and abs(pitch) < 0.05
    assert not any(clamped.values()) and power_limited == 0  # during the stand
    assert stood.max_torque_ratio < 1.0  # nothing demanded beyond a motor's limit
    assert np.max(rates) < 3.0  # [rad/s] no joint slammed


# ---------------------------------------------------------------- the emergency stop
@pytest.mark.slow
def test_the_remotes_emergency_stop_damps_the_robot_until_it_is_released_and_reset(robot):
    """L2 + B held on the (emulated) remote mid-stand: the behaviour ends with the stop
    named, the motors get pure damping whatever is commanded afterwards, and the latch is
    kept while the buttons are held and clears once they are released and reset."""
    events: list[tuple[str, dict]] = []
    with A1Emulator(default_column(), robot, EmulatorConfig(port=0)) as emulator:
        backend = connect(robot, emulator)
        layer = SafetyLayer(
            backend,
            robot,
            SafetyLimits(deadline=math.inf),
            on_event=lambda _t, text, **fields: events.append((text, fields)),
        )
        with layer:
            column = default_column()
            x, y, yaw = column.robot_start
            source = EstimatedStateSource(robot, StartPose(x, y, yaw, column.trays[0].height))
            runner = Runner(layer, robot, source)
            runner.reset()
            press_at = 200  # ticks into the stand
            seen = {"n": 0}

            def press(_state, _command):
                seen["n"] += 1
                if seen["n"] == press_at:
                    emulator.press(*EMERGENCY_STOP_BUTTONS)

            runner.on_tick = press
            held = runner.run(Hold(robot, config=HoldConfig(duration=2.0)))
            q0 = robot.standing_configuration()
            standing = RobotState(0.0, q0, np.zeros(robot.nv))
            hold = Hold(robot, q0)
            hold.start(standing, layer.dt)
            command = hold.tick(standing)  # a full-gain command keeps coming...
            for _ in range(3):
                with pytest.raises(BackendError, match="damping latched"):
                    layer.step(command)
            damped = emulator.applied  # ...and the motors get damping: the latch's
            refused = layer.reset_damping()
            emulator.press()  # released
            layer.damp()
            cleared = layer.reset_damping()
            layer.step(command)
            after = emulator.applied
    assert emulator.error is None
    assert not held.ok and "emergency stop" in held.reason
    assert press_at <= held.ticks <= press_at + 2  # seen in the first state that carries it
    assert layer.faults["operator_stop"] == 1
    assert not (damped.kp.any() or damped.dq.any() or damped.tau.any())
    np.testing.assert_allclose(damped.kd, DAMPING)
    assert refused is False and cleared is True
    causes = [fields.get("cause") for text, fields in events if text == "safety: damping latched"]
    assert causes == ["operator_stop"]
    np.testing.assert_allclose(after.kp, command.kp)  # driven again after the reset


# ------------------------------------------------------------------ the command line
@pytest.mark.slow
def test_the_emulate_command_serves_a_backend_in_another_process(robot):
    """``python -m player emulate``: its arm moves where the command says, and it stops by
    itself after ``--max-packets``."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    client_port = probe.getsockname()[1]
    probe.close()
    argv = [sys.executable, "-m", "player", "emulate", "--port", "0", "--client-port",
            str(client_port), "--max-seconds", "120", "--max-packets", "400"]  # fmt: skip
    with subprocess.Popen(argv, stdout=subprocess.PIPE, text=True) as emulator:
        try:
            line = emulator.stdout.readline()
            port = int(re.search(r"on 127\.0\.0\.1:(\d+)", line).group(1))
            config = A1BackendConfig(
                robot_address="127.0.0.1",
                robot_port=port,
                local_port=client_port,
                receive_timeout=1.0,
                reset_timeout=10.0,
            )
            with A1Backend(robot, EmulatorArmBus(("127.0.0.1", port)), config) as backend:
                first = backend.reset()
                kp, kd = HOLD_GAINS.vectors(robot)
                command = MotorCommand.zeros(16)
                command.kp[:], command.kd[:] = kp, kd
                command.q[:] = first.joint_position
                command.q[12] += 0.3  # turn the arm's yaw by 0.3 rad
                for _ in range(400):
                    last = backend.step(command)
            out, _ = emulator.communicate(timeout=60)
        finally:
            emulator.kill()
    assert emulator.returncode == 0
    assert "stopped (max packets): 400 commands" in out
    assert last.time == pytest.approx(0.4)
    assert last.joint_position[12] == pytest.approx(first.joint_position[12] + 0.3, abs=0.03)
    assert backend.link.timeouts == 0
