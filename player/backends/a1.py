"""``A1Backend``: the real A1 (or its loopback emulator) over the SDK's low-level UDP link.

Each ``step`` encodes the twelve leg motors' commands into one ``LowCmd`` (servo mode
0x0A in the SDK's motor slots, level flag ``LOWLEVEL``; :mod:`player.backends.a1_codec`),
sends it to the robot, sends the arm's four to the :class:`~player.backends.arm_bus.ArmBus`,
then waits up to ``receive_timeout`` for a fresh ``LowState``. It drains the socket and
keeps the newest valid packet; everything else is counted in :attr:`A1Backend.link`:

- from another address or port than the robot's: ``rejected["foreign_sender"]``;
- wrong length, CRC or level flag: ``rejected["length" | "crc" | "level_flag"]`` (the
  codec's :class:`~player.backends.a1_codec.PacketRejects`);
- a robot clock ``tick`` older than the newest accepted (delayed, reordered):
  ``rejected["out_of_order"]``; the same tick again: ``duplicates``; a valid packet
  overtaken by a newer one in the same drain: ``superseded``;
- a jump of the robot's clock by more than 1.5 periods (states dropped on the way, or a
  slow loop): ``missed_states`` (periods skipped);
- no fresh state in time: ``timeouts``; the step then returns the last measurement
  again, its ``time`` not advanced (the "no new packet" convention of
  :class:`~player.backends.safety_layer.SafetyLayer`, which latches damping after
  ``stale_ticks`` of them).
- the arm: a numbered reading (``ArmReading.sequence`` > 0) that did not advance since the
  last step counts in ``arm_stale``; ``arm_stale_steps`` such steps in a row raise a
  :class:`~player.exceptions.SensorError` naming the bus (the safety layer then latches
  damping): the legs' packets alone must not keep a blind arm under command.

The :class:`~player.messages.Measurement` holds only what the robot measures
(``true_state=None``): encoders and ``tauEst`` in the model's joint order, the IMU with its
quaternion turned from the SDK's w, x, y, z to x, y, z, w (renormalised: float32 on the
wire), the foot forces as float newtons, and ``time`` from the robot's ``tick``, unwrapped
(a u32 of :data:`TICK_PERIOD`; 0 at ``reset``), so that a repeated packet repeats the time.

Nothing is sent before the first valid ``LowState``: ``reset`` waits for one (``BackendError``
after ``reset_timeout``), so the robot must stream its state before it is commanded (the
emulator does; whether a real A1 does is not confirmed, see ``docs/a1_protocol.md``). Only
loopback (127.0.0.0/8) and the A1's own ``192.168.123.10`` are accepted as the robot's
address. The loop is not paced here: a step lasts until the fresh state arrives (a robot
streaming at 1 kHz paces it; the lockstep emulator answers at once).
"""

from __future__ import annotations

import contextlib
import ipaddress
import math
import select
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from models.robot_model import RobotModel
from player.backends.a1_codec import (
    MODEL_LEG_JOINT_NAMES,
    MODEL_LEG_TO_SDK_MOTOR,
    MOTOR_MODE_SERVO,
    SDK_LEG_INDEX,
    UDP_LOCAL_PORT,
    UDP_ROBOT_IP,
    UDP_ROBOT_PORT,
    LowCmd,
    LowState,
    PacketError,
    PacketRejects,
    RejectReason,
    decode_low_state,
    encode_low_cmd,
)
from player.backends.a1_remote import EMERGENCY_STOP_BUTTONS, button_mask, buttons_held
from player.backends.arm_bus import N_ARM_JOINTS, ArmBus, ArmReading
from player.backends.base import (
    DAMPING,
    Backend,
    check_command_shape,
    check_finite,
    describe_bad_command,
)
from player.backends.safety_limits import STALE_TICKS
from player.exceptions import BackendError, SensorError
from player.messages import ImuReading, Measurement, MotorCommand

TICK_PERIOD = 1e-6  # [s] per count of LowState.tick: comm.h says "(unit: us)"; unconfirmed
TICK_WRAP = 1 << 32  # the tick is a u32: it wraps every 4295 s at 1 us
# [N] per raw count of LowState.footForce. The A1 sends uncalibrated sensor counts (int16;
# no published scale, docs/a1_protocol.md); 1 N per count is what the emulator sends and a
# placeholder for the robot until a calibration replaces it.
FOOT_FORCE_SCALE = 1.0
A1_ADDRESS = UDP_ROBOT_IP  # the only non-loopback robot address accepted
LINK_REJECTS = (*(reason.value for reason in RejectReason), "foreign_sender", "out_of_order")
_MODEL_LEGS = ("FL", "FR", "RL", "RR")
_FOOT_SDK = np.array([SDK_LEG_INDEX[leg] for leg in _MODEL_LEGS])  # model foot -> SDK: 1, 0, 3, 2
_LEG_SLOTS = np.array(MODEL_LEG_TO_SDK_MOTOR)  # an index array: faster than a list
_XYZW = np.array([1, 2, 3, 0])  # of a w, x, y, z quaternion
_FLOAT32_MAX = float(np.finfo(np.float32).max)  # a larger value would go out as inf


_SPIN = 2e-4  # [s] the end of a wait spent spinning, not sleeping (sleep overshoots)


def check_robot_address(address: str) -> str:
    """``address`` if the backend may send to it: loopback (127.0.0.0/8) or the A1's own.

    Raises:
        ValueError: any other address (naming it).
    """
    try:
        parsed = ipaddress.ip_address(address)
    except ValueError:
        raise ValueError(
            f"robot address {address!r} is not an IP address: use 127.x.x.x (an emulator) "
            f"or {A1_ADDRESS} (the A1)"
        ) from None
    if (parsed.version == 4 and parsed.is_loopback) or address == A1_ADDRESS:
        return address
    raise ValueError(
        f"robot address {address} refused: only loopback (127.0.0.0/8, an emulator) or the "
        f"A1's {A1_ADDRESS} are accepted"
    )


@dataclass(frozen=True, slots=True)
class A1BackendConfig:
    """Where the robot is and how long to wait for it.

    Attributes:
        robot_address: the robot's IPv4 address (:func:`check_robot_address`).
        robot_port: its UDP port (the SDK's 8007).
        local_port: the port the backend binds (the SDK's 8080; 0: any free port). It binds
            127.0.0.1 for a loopback robot, every interface for the A1.
        dt: [s] control period.
        receive_timeout: [s] how long a step waits for a fresh state after sending.
        reset_timeout: [s] how long ``reset`` waits for the first valid state.
        damping: [N m s / rad or N s / m] the kd of ``damp``.
        tick_period: [s] per count of the robot's ``tick``.
        foot_force_scale: [N] per raw foot force count.
        emergency_stop_buttons: the remote's buttons that, held together, are the
            emergency stop (``Measurement.operator_stop``; names of
            :data:`~player.backends.a1_remote.BUTTONS`).
        arm_stale_steps: steps in a row whose arm reading did not advance (a numbered bus)
            before the step raises (:data:`~player.backends.safety_limits.STALE_TICKS`,
            as for the legs' state).
        pace: send each command at the next slot of a ``dt`` grid of the wall clock, so
            the loop runs at the robot's rate however fast the controller is (``None``:
            on for the A1, off for a loopback emulator, whose physics is stepped by the
            commands themselves).
    """

    robot_address: str = UDP_ROBOT_IP
    robot_port: int = UDP_ROBOT_PORT
    local_port: int = UDP_LOCAL_PORT
    dt: float = 0.001
    receive_timeout: float = 0.0009
    reset_timeout: float = 1.0
    damping: float = DAMPING
    tick_period: float = TICK_PERIOD
    foot_force_scale: float = FOOT_FORCE_SCALE
    emergency_stop_buttons: tuple[str, ...] = EMERGENCY_STOP_BUTTONS
    arm_stale_steps: int = STALE_TICKS
    pace: bool | None = None

    def __post_init__(self) -> None:
        check_robot_address(self.robot_address)
        if not self.emergency_stop_buttons:
            raise ValueError("A1BackendConfig.emergency_stop_buttons must name a button")
        button_mask(self.emergency_stop_buttons)  # raises on an unknown name
        if self.arm_stale_steps < 1:
            raise ValueError(
                f"A1BackendConfig.arm_stale_steps must be >= 1, got {self.arm_stale_steps}"
            )
        for name in ("dt", "receive_timeout", "reset_timeout", "tick_period"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"A1BackendConfig.{name} must be > 0, got {getattr(self, name)}")


@dataclass(slots=True)
class LinkCounters:
    """What crossed the link since the backend was made.

    Attributes:
        sent: ``LowCmd`` packets sent.
        received: datagrams read from the socket (valid or not).
        accepted: states made into measurements.
        rejected: datagrams refused, by reason (:data:`LINK_REJECTS`, every one from 0).
        duplicates: valid states of a tick already accepted.
        superseded: valid fresh states overtaken by a newer one in the same drain.
        missed_states: robot periods skipped between two accepted states.
        timeouts: steps (and damps) with no fresh state within ``receive_timeout``.
        arm_stale: steps whose (numbered) arm reading had not advanced since the last.
        late_sends: paced steps that came more than half a period after their slot (the
            loop fell behind the robot's clock; the next slot restarts from now).
    """

    sent: int = 0
    received: int = 0
    accepted: int = 0
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(LINK_REJECTS, 0))
    duplicates: int = 0
    superseded: int = 0
    missed_states: int = 0
    timeouts: int = 0
    arm_stale: int = 0
    late_sends: int = 0


class A1Backend(Backend):
    """The A1 over UDP, its arm over an :class:`ArmBus`.

    Args:
        robot: the robot model (its 16 motors: the 12 legs then the 4 arm joints).
        arm: the arm's bus.
        config: addresses and timeouts.
        clock, sleep: [s] the wall clock and the sleep of the pacing (injectable for tests).

    Attributes:
        link: the link's counters.
        packet_rejects: the codec's count of malformed states (also in ``link.rejected``).
        robot_address: (host, port) of the robot.
    """

    def __init__(
        self,
        robot: RobotModel,
        arm: ArmBus,
        config: A1BackendConfig = A1BackendConfig(),
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        names = robot.actuated_joint_names
        if tuple(names[:12]) != MODEL_LEG_JOINT_NAMES or len(names) != 12 + N_ARM_JOINTS:
            raise BackendError(f"A1Backend needs the 12 leg motors then 4 arm motors, got {names}")
        self.config, self.dt, self.arm = config, config.dt, arm
        self.robot_address = (check_robot_address(config.robot_address), config.robot_port)
        self.link = LinkCounters()
        self.packet_rejects = PacketRejects()
        self._n = len(names)
        self._stop_mask = button_mask(config.emergency_stop_buttons)
        self._damping = MotorCommand.damping(np.full(self._n, config.damping))
        self._fields = np.zeros((5, self._n))  # the command being sent: q, dq, kp, kd, tau
        self._magnitude = np.zeros((5, self._n))
        self._legs, self._arm_fields = self._fields[:, :12], self._fields[:, 12:]  # views
        self._period_ticks = config.dt / config.tick_period  # robot ticks per period
        # One LowCmd whose arrays are refilled each step (encode reads them).
        self._cmd = LowCmd.zeros()
        self._cmd.mode[_LEG_SLOTS] = MOTOR_MODE_SERVO
        cmd = self._cmd
        self._cmd_fields = (cmd.q, cmd.dq, cmd.kp, cmd.kd, cmd.tau)  # MOTOR_COMMAND_FIELDS order
        self._buffer = bytearray(4096)  # larger than any valid packet: a longer one is cut
        self._view = memoryview(self._buffer)
        self._last: Measurement | None = None
        self._last_tick = 0
        self._elapsed = 0  # robot ticks since reset
        self._arm_sequence = 0  # of the last arm reading used
        self._arm_stale = 0  # steps in a row it did not advance
        loopback = ipaddress.ip_address(config.robot_address).is_loopback
        self.pace = (not loopback) if config.pace is None else config.pace
        self._clock, self._sleep = clock, sleep
        self._slot: float | None = None  # [s] perf_counter time of the next send
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind(("127.0.0.1" if loopback else "", config.local_port))
        except OSError:
            self._socket.close()
            raise
        self._socket.setblocking(False)
        self._closed = False

    @property
    def local_address(self) -> tuple[str, int]:
        """(host, port) the backend sends from and listens on."""
        host, port = self._socket.getsockname()
        return str(host), int(port)

    # ------------------------------------------------------------------ the seam
    def reset(self) -> Measurement:
        """Wait for the first valid state (and the arm's), sending nothing before it.

        Raises:
            BackendError: no valid state within ``reset_timeout`` (nothing was sent), or
                the arm did not answer.
        """
        self._last, self._slot = None, None
        timeout = self.config.reset_timeout
        state = self._receive(timeout)
        if state is None:
            raise BackendError(
                f"A1Backend.reset: no valid LowState from {self.robot_address[0]}:"
                f"{self.robot_address[1]} within {timeout:g} s ({self.link.received} datagrams, "
                f"rejected {self._rejects_text()}); nothing was sent"
            )
        self.arm.request()
        arm = self.arm.read(timeout)
        if arm is None:
            raise BackendError(f"A1Backend.reset: the arm did not answer within {timeout:g} s")
        self.link.accepted += 1
        self._arm_sequence, self._arm_stale = arm.sequence, 0
        self._elapsed = 0
        self._last_tick = state.tick
        self._last = self._measurement(state, arm, 0.0)
        return self._last

    def step(self, command: MotorCommand) -> Measurement:
        """Send ``command`` (legs over UDP, arm over its bus) and return the newest state.

        Raises:
            BackendError: before ``reset`` (nothing is sent), or a misshaped or non-finite
                command (nothing is sent).
            SensorError: the fresh state holds a NaN or inf.
        """
        last = self._last
        if last is None:
            raise BackendError(
                "A1Backend.step before reset: no valid LowState yet, so nothing is sent"
            )
        self._check(command)
        # What came since the last step: read first, so the socket has room for the reply.
        early = self._drain()
        if self.pace:
            self._wait_for_slot()
        self._send()
        state = self._receive(self.config.receive_timeout, early)
        if state is None:
            self.link.timeouts += 1
            return last  # stale: its time does not advance
        arm = self.arm.read()
        if arm is None:  # pragma: no cover - reset had a reading
            raise BackendError("A1Backend.step: the arm bus lost its reading")
        self._check_arm_fresh(arm)
        self.link.accepted += 1
        steps = (state.tick - self._last_tick) % TICK_WRAP
        self._last_tick = state.tick
        self._elapsed += steps
        if steps > 1.5 * self._period_ticks:
            self.link.missed_states += round(steps / self._period_ticks) - 1
        self._last = self._measurement(state, arm, self._elapsed * self.config.tick_period)
        return self._last

    def _check_arm_fresh(self, arm: ArmReading) -> None:
        """Count a numbered arm reading that did not advance; raise after
        ``arm_stale_steps`` in a row."""
        if arm.sequence == 0:  # the bus does not number its replies
            return
        if arm.sequence != self._arm_sequence:
            self._arm_sequence, self._arm_stale = arm.sequence, 0
            return
        self.link.arm_stale += 1
        self._arm_stale += 1
        if self._arm_stale >= self.config.arm_stale_steps:
            raise SensorError(
                f"A1Backend: the arm bus ({type(self.arm).__name__}) gave no fresh reading for "
                f"{self._arm_stale} steps (reply {arm.sequence} repeated): its motors may not "
                f"be answering"
            )

    def damp(self) -> Measurement:
        """Pure damping for one period: kp 0, dq 0, tau 0, kd ``config.damping``."""
        return self.step(self._damping)

    def _wait_for_slot(self) -> None:
        """Sleep, then spin the last 0.2 ms, until the next slot of the ``dt`` grid; a
        step that comes over half a period late is counted and restarts the grid."""
        clock = self._clock
        now = clock()
        slot = now if self._slot is None else self._slot
        if now > slot + 0.5 * self.dt:
            self.link.late_sends += 1
            slot = now
        elif now < slot:
            if slot - now > _SPIN:
                self._sleep(slot - now - _SPIN)
            while clock() < slot:
                pass
        self._slot = slot + self.dt

    def _send(self) -> None:
        """Send the checked command's buffers: the legs over UDP, the arm over its bus."""
        for target, row in zip(self._cmd_fields, self._legs, strict=True):
            target[_LEG_SLOTS] = row  # model order -> SDK slots
        self.arm.send(*self._arm_fields)
        self._socket.sendto(encode_low_cmd(self._cmd), self.robot_address)
        self.link.sent += 1

    def close(self) -> None:
        """Leave the motors damped (one damping command, if the robot was ever heard; sent,
        not waited for), then close the socket and the arm's bus: what the drivers do when
        packets stop is not documented, so the last command they get must be a safe one."""
        if not self._closed:
            if self._last is not None:  # sent, not waited for: the link may be gone
                with contextlib.suppress(BackendError, OSError):
                    self._check(self._damping)
                    self._send()
            self._closed = True
            self._socket.close()
            self.arm.close()
            if self.depth_camera is not None:
                self.depth_camera.close()

    # ---------------------------------------------------------------- receiving
    def _receive(self, timeout: float, best: LowState | None = None) -> LowState | None:
        """The newest valid state fresher than ``best`` (or, without it, than the last
        accepted) that arrives within ``timeout`` [s], the socket drained; else ``best``."""
        deadline = time.perf_counter() + timeout
        while True:
            newest = self._drain(best)
            if newest is not best:
                return newest
            remaining = deadline - time.perf_counter()
            if remaining <= 0.0 or not select.select([self._socket], [], [], remaining)[0]:
                return best

    def _drain(self, best: LowState | None = None) -> LowState | None:
        """Read every waiting datagram; the newest valid state fresher than ``best`` (or the
        last accepted) among them, else ``best``."""
        link, robot, view = self.link, self.robot_address, self._view
        if best is not None:
            newest: int | None = best.tick
        else:
            newest = self._last_tick if self._last is not None else None
        while True:
            try:
                size, sender = self._socket.recvfrom_into(self._buffer)
            except BlockingIOError:
                return best
            link.received += 1
            if sender != robot:
                link.rejected["foreign_sender"] += 1
                continue
            try:
                state = decode_low_state(view[:size])
            except PacketError as error:
                self.packet_rejects.record(error)
                link.rejected[error.reason.value] += 1
                continue
            if newest is not None:
                ahead = (state.tick - newest) % TICK_WRAP
                if ahead == 0:
                    link.duplicates += 1
                    continue
                if ahead >= TICK_WRAP // 2:
                    link.rejected["out_of_order"] += 1
                    continue
            if best is not None:
                link.superseded += 1
            best, newest = state, state.tick

    def _measurement(self, state: LowState, arm: ArmReading, time_: float) -> Measurement:
        """The measurement of a valid state, model order, SI units.

        Raises:
            SensorError: a reading is NaN or inf (named).
        """
        quaternion = state.imu_quaternion[_XYZW]
        norm = math.sqrt(float(quaternion.dot(quaternion)))
        if norm > 0.0:
            quaternion /= norm
        # footForce: raw int16 sensor counts, SDK leg order FR, FL, RR, RL -> [N], model order
        foot_force = state.foot_force[_FOOT_SDK] * self.config.foot_force_scale
        measurement = Measurement(
            time=time_,
            joint_position=np.concatenate((state.q[_LEG_SLOTS], arm.q)),
            joint_velocity=np.concatenate((state.dq[_LEG_SLOTS], arm.dq)),
            joint_torque=np.concatenate((state.tau_est[_LEG_SLOTS], arm.tau)),
            imu=ImuReading(quaternion, state.imu_gyroscope, state.imu_accelerometer),
            foot_force=foot_force,
            true_state=None,
            operator_stop=buttons_held(state.wireless_remote, self._stop_mask),
        )
        check_finite(
            ("joint_position", measurement.joint_position),
            ("joint_velocity", measurement.joint_velocity),
            ("joint_torque", measurement.joint_torque),
            ("imu.orientation", quaternion),
            ("imu.angular_velocity", state.imu_gyroscope),
            ("imu.linear_acceleration", state.imu_accelerometer),
        )
        return measurement

    # ------------------------------------------------------------------ helpers
    def _check(self, command: MotorCommand) -> None:
        """Copy ``command`` into the field buffer (5, n); raise :class:`BackendError` naming
        the first misshaped, non-finite or beyond-float32 field (nothing is sent)."""
        check_command_shape(command, self._n)
        fields = self._fields
        arrays = (command.q, command.dq, command.kp, command.kd, command.tau)
        for index, array in enumerate(arrays):
            fields[index] = array
        np.abs(fields, out=self._magnitude)
        if float(self._magnitude.max()) <= _FLOAT32_MAX:  # False for a NaN too
            return
        raise BackendError(describe_bad_command(fields, "not a finite float32", _FLOAT32_MAX))

    def _rejects_text(self) -> str:
        rejected = {k: v for k, v in self.link.rejected.items() if v}
        return ", ".join(f"{k} {v}" for k, v in rejected.items()) or "none"
