"""``A1Emulator``: the A1 on loopback, MuJoCo behind the SDK's low-level UDP packets.

It listens on 127.0.0.1 (the robot's port 8007 by default) and plays the robot's side of
the link for :class:`~player.backends.a1.A1Backend`, with
``MujocoBackend(measured_only=True)`` as the robot: noisy IMU, encoders, foot forces, no
truth on the wire (the simulator's truth stays readable in-process, ``emulator.sim``).

**Lockstep.** Each valid ``LowCmd`` runs exactly one physics period (1 ms) under that
command and is answered at once with the ``LowState`` of the simulated sensors (encoded
with :mod:`~player.backends.a1_codec`; ``tick`` advances by one period). The robot's time is
therefore the commands' count, not the wall clock: runs are deterministic and go as fast
as both sides compute, and a late controller never finds the robot moved on without it.
A real robot keeps its own 1 kHz whatever the controller does: the emulator tests the
packets and how the backend handles them, not real-time behaviour.

Before the first ``LowCmd``, when the backend must not send anything yet, the emulator
sends its initial state every ``1 / rate`` s to the client address (127.0.0.1, the SDK's
port 8080 by default, or :meth:`A1Emulator.stream_to`), unchanged in time (no physics runs
before a command); afterwards it sends only in reply, to the sender of each command. So a
second ``A1Backend.reset`` against a running emulator finds no state and times out.

Only loopback senders are served, only loopback addresses are sent to. A motor slot not
in servo mode (0x0A) gets no torque (the driver's other modes are not modelled); a ``q``
at ``PosStopF`` or a ``dq`` at ``VelStopF`` switches that loop off, as the SDK says.

**The arm** is on its own bus on the robot (:mod:`player.backends.arm_bus`). Here it takes
the private arm message of :class:`~player.backends.arm_bus.EmulatorArmBus` on the same
port: an arm command is kept for the next physics period (the backend sends it just before
the ``LowCmd``, so on loopback it is read first), an arm query is answered at once, and
after each period the arm's state goes to the arm's sender before the ``LowState`` goes
out. An arm that has had no command applies no torque, like an idle driver.

Bounded: :meth:`A1Emulator.serve` returns after ``max_seconds`` of wall time or
``max_packets`` commands. ``link_up = False`` simulates link loss: every datagram is
dropped and nothing is sent until it is set again.

Command line: ``python -m player emulate [--column FILE] [--port N] [--client-port N]
[--rate HZ] [--max-seconds S] [--max-packets N]``.
"""

from __future__ import annotations

import argparse
import math
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Self

import numpy as np

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.backends.a1 import FOOT_FORCE_SCALE, TICK_PERIOD, TICK_WRAP
from player.backends.a1_codec import (
    LOW_CMD,
    MODEL_LEG_TO_SDK_MOTOR,
    MOTOR_MODE_SERVO,
    N_MOTORS,
    POS_STOP_F,
    SDK_LEG_INDEX,
    UDP_LOCAL_PORT,
    UDP_ROBOT_PORT,
    VEL_STOP_F,
    LowState,
    PacketError,
    RejectReason,
    decode_low_cmd,
    encode_low_state,
)
from player.backends.a1_remote import REMOTE_SIZE, RemoteReading, button_mask, encode_remote
from player.backends.arm_bus import (
    ARM_COMMAND_SIZE,
    ARM_COMMAND_TAG,
    ARM_QUERY_TAG,
    N_ARM_JOINTS,
    check_loopback,
    decode_arm_command,
    encode_arm_state,
)
from player.backends.emulator_camera import CameraServer
from player.messages import Measurement, MotorCommand

LOOPBACK = "127.0.0.1"
_LEG_SLOTS = np.array(MODEL_LEG_TO_SDK_MOTOR)
_FOOT_SDK = np.array([SDK_LEG_INDEX[leg] for leg in ("FL", "FR", "RL", "RR")])
_WXYZ = np.array([3, 0, 1, 2])  # of an x, y, z, w quaternion
_INT16 = np.iinfo(np.int16)
EMULATOR_REJECTS = (*(reason.value for reason in RejectReason), "foreign_sender", "unknown")


@dataclass(frozen=True, slots=True)
class EmulatorConfig:
    """Where the emulator listens and what its robot sends.

    Attributes:
        port: UDP port on 127.0.0.1 (the SDK's robot port 8007; 0: any free port).
        client_port: where the state goes on 127.0.0.1 before the first command.
        rate: [Hz] of that stream.
        tick_period: [s] per count of ``LowState.tick``.
        initial_tick: the robot clock's first value (a u32; near 2**32 to test the wrap).
        foot_force_scale: [N] per raw foot force count sent.
        imu_seed: seed of the simulated IMU's noise.
        camera_port: TCP port on 127.0.0.1 of the depth camera
            (:mod:`player.backends.emulator_camera`; 0: any free port; None: ``port + 1``,
            or any free port when ``port`` is 0).
    """

    port: int = UDP_ROBOT_PORT
    client_port: int = UDP_LOCAL_PORT
    rate: float = 1000.0
    tick_period: float = TICK_PERIOD
    initial_tick: int = 0
    foot_force_scale: float = FOOT_FORCE_SCALE
    imu_seed: int = 0
    camera_port: int | None = None

    def __post_init__(self) -> None:
        if self.camera_port is not None and not 0 <= self.camera_port <= 0xFFFF:
            raise ValueError(
                f"EmulatorConfig: camera_port must be 0..65535, got {self.camera_port}"
            )
        if not (0 <= self.port <= 0xFFFF and 0 < self.client_port <= 0xFFFF):
            raise ValueError(
                f"EmulatorConfig: port must be 0..65535 and client_port 1..65535, got "
                f"{self.port} and {self.client_port}"
            )
        if not (self.rate > 0.0 and self.tick_period > 0.0 and self.foot_force_scale > 0.0):
            raise ValueError(
                f"EmulatorConfig: rate, tick_period and foot_force_scale must be > 0, got "
                f"{self.rate}, {self.tick_period}, {self.foot_force_scale}"
            )


@dataclass(slots=True)
class EmulatorCounters:
    """What the emulator served.

    Attributes:
        commands: ``LowCmd`` packets served, one physics period each.
        states_sent: ``LowState`` replies.
        streamed: states sent before the first command.
        arm_commands: arm commands received.
        arm_queries: arm queries answered.
        rejected: datagrams refused by reason (:data:`EMULATOR_REJECTS`).
        dropped: datagrams dropped while the link was down.
        busy: [s] wall time spent serving commands, from the datagram read to the reply
            encoded (decode, one physics period, encode; not the sends).
    """

    commands: int = 0
    states_sent: int = 0
    streamed: int = 0
    arm_commands: int = 0
    arm_queries: int = 0
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(EMULATOR_REJECTS, 0))
    dropped: int = 0
    busy: float = 0.0


def rpy_from_xyzw(quaternion: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] (3,) of a unit quaternion x, y, z, w (Z-Y-X angles)."""
    x, y, z, w = (float(c) for c in quaternion)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


class A1Emulator:
    """The simulated A1 behind its UDP link, on 127.0.0.1.

    Args:
        column: the column to simulate (the robot starts at its ``stand`` keyframe).
        robot: the robot model.
        config: ports, rates and the robot's units.

    Attributes:
        sim: the simulator (its truth is for in-process judges only).
        counters: what was served.
        link_up: ``False`` drops every datagram and sends nothing (link loss).
        remote: the 40 ``wirelessRemote`` bytes every state carries (:meth:`press`).
        error: what ended a :meth:`start` thread, if it failed.
    """

    def __init__(
        self, column: ColumnGeometry, robot: RobotModel, config: EmulatorConfig = EmulatorConfig()
    ) -> None:
        from player.backends.mujoco import MujocoBackend, MujocoBackendConfig

        self.config = config
        self.sim = MujocoBackend(
            column, robot, MujocoBackendConfig(measured_only=True, imu_seed=config.imu_seed)
        )
        self.counters = EmulatorCounters()
        self.link_up = True
        self.remote = bytes(REMOTE_SIZE)  # no button held
        self.error: BaseException | None = None
        self._period_ticks = round(self.sim.dt / config.tick_period)
        self._tick = config.initial_tick % TICK_WRAP
        n = len(robot.actuated_joint_names)
        self._fields = np.zeros((5, n))  # the command applied: q, dq, kp, kd, tau
        self._command = MotorCommand(*self._fields)
        self._arm_command = np.zeros((5, N_ARM_JOINTS))  # idle until commanded
        self._modes = np.zeros(N_MOTORS, np.uint8)
        self._arm_client: tuple[str, int] | None = None
        self._client = (LOOPBACK, config.client_port)
        self._streaming = True
        self._measurement = self.sim.reset()
        self._state_packet = encode_low_state(self._low_state(self._measurement))
        self._buffer = bytearray(4096)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind((LOOPBACK, config.port))
        except OSError:
            self.sim.close()
            self._socket.close()
            raise
        self._socket.setblocking(False)
        camera = self.sim.depth_camera
        assert camera is not None  # the scene always has one
        try:
            camera_port = config.camera_port
            if camera_port is None:
                camera_port = config.port + 1 if config.port else 0
            self.camera = CameraServer(camera, camera_port, lambda: self.sim.data.time)
        except OSError:
            self.sim.close()
            self._socket.close()
            raise
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._closed = False

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) the emulator listens on: the backend's robot address."""
        host, port = self._socket.getsockname()
        return str(host), int(port)

    @property
    def measurement(self) -> Measurement:
        """What the simulated sensors read after the last period."""
        return self._measurement

    @property
    def applied(self) -> MotorCommand:
        """A copy of the command the motors applied in the last period (model order)."""
        return MotorCommand(*self._fields.copy())

    def press(self, *buttons: str) -> None:
        """Hold ``buttons`` (names of :data:`~player.backends.a1_remote.BUTTONS`) on the
        emulated remote from the next state on; no name releases every button."""
        self.remote = encode_remote(RemoteReading(button_mask(buttons), 0.0, 0.0, 0.0, 0.0, 0.0))

    def place(self, q: np.ndarray) -> None:
        """Start the robot at configuration ``q`` (nq,) at rest instead of the ``stand``
        keyframe (e.g. lying, to test standing up); only before serving."""
        if self.counters.commands:
            raise RuntimeError("A1Emulator.place after the first command")
        self._measurement = self.sim.set_state(q, np.zeros(len(q) - 1))  # nv = nq - 1
        self._state_packet = encode_low_state(self._low_state(self._measurement))

    def stream_to(self, address: tuple[str, int]) -> None:
        """Send the state stream before the first command to ``address`` (loopback only)."""
        host, port = address
        if not 0 < int(port) <= 0xFFFF:
            raise ValueError(f"stream_to: port {port} is not 1..65535")
        self._client = (check_loopback(host), int(port))

    # --------------------------------------------------------------------- serving
    def serve(
        self,
        max_seconds: float = 600.0,
        max_packets: int | None = None,
        stop: threading.Event | None = None,
    ) -> str:
        """Serve commands until a bound is reached or ``stop`` is set.

        Args:
            max_seconds: [s] of wall time.
            max_packets: commands (physics periods) to serve; ``None``: no bound.
            stop: set to end the loop (within 50 ms).

        Returns:
            Why it ended: ``"max seconds"``, ``"max packets"`` or ``"stopped"``.
        """
        try:
            return self._serve(max_seconds, max_packets, stop)
        finally:  # the depth render's GL context belongs to this thread: release it here
            self.camera.camera.close()

    def _serve(
        self, max_seconds: float, max_packets: int | None, stop: threading.Event | None
    ) -> str:
        clock = time.perf_counter
        end = clock() + max_seconds
        period = 1.0 / self.config.rate
        next_stream = clock()
        counters = self.counters
        while True:
            if stop is not None and stop.is_set():
                return "stopped"
            if max_packets is not None and counters.commands >= max_packets:
                return "max packets"
            now = clock()
            if now >= end:
                return "max seconds"
            wait = min(end - now, 0.05)
            if self._streaming:
                if now >= next_stream:
                    if self.link_up:
                        self._socket.sendto(self._state_packet, self._client)
                        counters.streamed += 1
                    next_stream = max(next_stream + period, now)
                wait = min(wait, max(next_stream - clock(), 0.0))
            ready = select.select([self._socket, *self.camera.sockets()], [], [], wait)[0]
            if self._socket in ready:
                self._serve_waiting(max_packets)
                ready.remove(self._socket)
            if ready:
                self.camera.handle(ready)

    def _serve_waiting(self, max_packets: int | None) -> None:
        """Handle every datagram waiting, in order of arrival."""
        counters, view = self.counters, memoryview(self._buffer)
        while max_packets is None or counters.commands < max_packets:
            try:
                size, sender = self._socket.recvfrom_into(self._buffer)
            except BlockingIOError:
                return
            if not self.link_up:
                counters.dropped += 1
            elif not str(sender[0]).startswith("127."):
                counters.rejected["foreign_sender"] += 1
            elif size == ARM_COMMAND_SIZE and view[:4] == ARM_COMMAND_TAG:
                self._arm_command[:] = decode_arm_command(view[:size])
                self._arm_client = sender
                counters.arm_commands += 1
            elif size == len(ARM_QUERY_TAG) and view[:4] == ARM_QUERY_TAG:
                self._arm_client = sender
                counters.arm_queries += 1
                self._socket.sendto(self._arm_state(), sender)
            elif size == LOW_CMD.size:
                self._serve_command(view[:size], sender)
            else:
                counters.rejected["unknown"] += 1

    def _serve_command(self, packet: memoryview, sender: tuple[str, int]) -> None:
        """One physics period under a ``LowCmd`` packet, answered with the new state."""
        start = time.perf_counter()
        try:
            cmd = decode_low_cmd(packet)
        except PacketError as error:
            self.counters.rejected[error.reason.value] += 1
            return
        self._streaming = False
        fields, slots = self._fields, _LEG_SLOTS
        servo = cmd.mode[slots] == MOTOR_MODE_SERVO
        legs = fields[:, :12]
        legs[0], legs[1], legs[2], legs[3], legs[4] = (
            cmd.q[slots],
            cmd.dq[slots],
            cmd.kp[slots],
            cmd.kd[slots],
            cmd.tau[slots],
        )
        position_loop = servo & (np.abs(legs[0]) < POS_STOP_F)
        rate_loop = servo & (np.abs(legs[1]) < VEL_STOP_F)
        legs[2] *= position_loop
        legs[0] *= position_loop
        legs[3] *= rate_loop
        legs[1] *= rate_loop
        legs[4] *= servo
        fields[:, 12:] = self._arm_command
        self._modes[:] = cmd.mode
        self._measurement = self.sim.step(self._command)
        self._tick = (self._tick + self._period_ticks) % TICK_WRAP
        self.counters.commands += 1
        arm = self._arm_state()
        reply = encode_low_state(self._low_state(self._measurement))
        self.counters.busy += time.perf_counter() - start
        if self._arm_client is not None:  # first: the backend reads it after the LowState
            self._socket.sendto(arm, self._arm_client)
        self._socket.sendto(reply, sender)
        self.counters.states_sent += 1

    def _arm_state(self) -> bytes:
        """The arm's state message after the last period."""
        m, arm = self._measurement, slice(12, 12 + N_ARM_JOINTS)
        q, dq, tau = m.joint_position[arm], m.joint_velocity[arm], m.joint_torque[arm]
        return encode_arm_state(q, dq, tau, self.counters.commands)

    def _low_state(self, m: Measurement) -> LowState:
        """The ``LowState`` the robot would send for measurement ``m``."""
        motors = np.zeros((5, N_MOTORS))  # q, dq, tau_est, ddq, ddq_raw (not modelled: 0)
        slots = _LEG_SLOTS
        motors[0, slots] = m.joint_position[:12]
        motors[1, slots] = m.joint_velocity[:12]
        motors[2, slots] = m.joint_torque[:12]
        orientation = m.imu.orientation
        feet = np.zeros(4, np.int16)
        counts = np.rint(m.foot_force / self.config.foot_force_scale)  # raw int16 counts
        feet[_FOOT_SDK] = np.clip(counts, _INT16.min, _INT16.max)
        return LowState(
            imu_quaternion=orientation[_WXYZ],
            imu_gyroscope=np.asarray(m.imu.angular_velocity, dtype=float),
            imu_accelerometer=np.asarray(m.imu.linear_acceleration, dtype=float),
            imu_rpy=rpy_from_xyzw(orientation),
            imu_temperature=0,
            motor_mode=self._modes.copy(),
            q=motors[0],
            dq=motors[1],
            ddq=motors[3],
            tau_est=motors[2],
            q_raw=motors[0],
            dq_raw=motors[1],
            ddq_raw=motors[4],
            motor_temperature=np.zeros(N_MOTORS, np.int8),
            foot_force=feet,
            foot_force_est=np.zeros(4, np.int16),  # not modelled
            tick=self._tick,
            wireless_remote=self.remote,
        )

    # -------------------------------------------------------------------- threads
    def start(self, max_seconds: float = 600.0, max_packets: int | None = None) -> None:
        """Serve in a background thread (:meth:`stop` ends it)."""
        if self._thread is not None and self._thread.is_alive():
            raise RuntimeError("A1Emulator.start: already serving")
        self._stop.clear()
        self.error = None

        def target() -> None:
            try:
                self.serve(max_seconds, max_packets, self._stop)
            except BaseException as error:  # noqa: BLE001 - reported through .error
                self.error = error

        self._thread = threading.Thread(target=target, name="a1-emulator", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """End the background thread, if any, and wait for it."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def close(self) -> None:
        """Stop serving and release the socket and the simulator; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self.stop()
        self._socket.close()
        self.camera.close()
        self.sim.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ------------------------------------------------------------------ command line
def add_arguments(command: argparse.ArgumentParser) -> None:
    """The options of ``python -m player emulate``."""
    from models.column import DEFAULT_COLUMN_FILE

    command.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    command.add_argument(
        "--port", type=int, default=UDP_ROBOT_PORT, help="UDP port on 127.0.0.1 (0: any free)"
    )
    command.add_argument(
        "--client-port",
        type=int,
        default=UDP_LOCAL_PORT,
        help="where the state goes on 127.0.0.1 before the first command",
    )
    command.add_argument(
        "--rate", type=float, default=1000.0, help="[Hz] of that stream (lockstep afterwards)"
    )
    command.add_argument(
        "--max-seconds", type=float, default=600.0, help="[s] wall time before it stops"
    )
    command.add_argument(
        "--max-packets", type=int, default=None, help="commands served before it stops"
    )
    command.add_argument(
        "--camera-port",
        type=int,
        default=None,
        help="TCP port of the depth camera (default: --port + 1)",
    )


def run_from_cli(args: Any, say: Callable[[str], None] = print) -> int:
    """``python -m player emulate``: serve until a bound is reached (or Ctrl-C).

    Raises:
        ValueError: a bad option; OSError: the port is taken.
    """
    from models.column import load_column

    if not args.max_seconds > 0.0 or (args.max_packets is not None and args.max_packets < 1):
        raise ValueError("--max-seconds must be > 0 and --max-packets >= 1")
    column = load_column(args.column)
    config = EmulatorConfig(
        port=args.port, client_port=args.client_port, rate=args.rate, camera_port=args.camera_port
    )
    with A1Emulator(column, RobotModel(), config) as emulator:
        host, port = emulator.address
        bound = f"{args.max_packets} commands" if args.max_packets else "no command bound"
        say(
            f"A1 emulator on {host}:{port} (MuJoCo, lockstep: one 1 ms period per LowCmd), "
            f"depth camera on {emulator.camera.address[0]}:{emulator.camera.address[1]}; "
            f"state to {LOOPBACK}:{args.client_port} at {args.rate:g} Hz until the first "
            f"command; stops after {args.max_seconds:g} s or {bound}"
        )
        try:
            reason = emulator.serve(args.max_seconds, args.max_packets)
        except KeyboardInterrupt:
            reason = "interrupted"
        c = emulator.counters
        rejected = ", ".join(f"{k} {v}" for k, v in c.rejected.items() if v) or "none"
        say(
            f"stopped ({reason}): {c.commands} commands, {c.states_sent} states, "
            f"{c.streamed} streamed, {c.arm_commands} arm commands, rejected {rejected}"
        )
    return 0
