"""``ArmBus``: the roller arm's four motors, on their own bus beside the A1's legs.

The A1's low-level UDP link drives only the twelve leg motors (``LowCmd`` slots 0..11);
the arm is not on it. The model gives the arm A1-class motors
(``models.robot_description.ARM_JOINTS``: yaw, pitch and wrist 33.5 N m, 21 rad/s like the
A1's own joints; the extension is a lead screw rated 250 N, 0.1 m/s), so Unitree's
A1-class actuators on their own RS-485 bus, driven with the same law
``tau + kp (q - q_m) + kd (dq - dq_m)``, are the consistent choice for the real arm.

The real bus is :class:`~player.backends.unitree_motor_bus.UnitreeArmBus` (Unitree's A1
actuator frames over RS-485, through pyserial); here are the interface and the fakes:

- :class:`ArmBus`: send the four joints' command fields, ask for and read their state;
- :class:`LoopbackArmBus`: in-process, for tests (the other side calls :meth:`command`
  and :meth:`publish`);
- :class:`EmulatorArmBus`: the arm of ``python -m player emulate``, a private message on
  the emulator's loopback UDP port (not a Unitree protocol; loopback only):

  ===========  =====  ====================================================================
  message      bytes  layout (little-endian)
  ===========  =====  ====================================================================
  command      84     ``b"ARMC"``, then 20 f32: q, dq, kp, kd, tau of the 4 joints
  query        4      ``b"ARMQ"``: asks for a state, commands nothing
  state        56     ``b"ARMS"``, u32 sequence, then 12 f32: q, dq, tau of the 4 joints
  ===========  =====  ====================================================================

As on an RS-485 bus, where a motor answers the frame sent to it, a state comes only after
a command or a query. A bus numbers its readings (``ArmReading.sequence``) so that
:class:`~player.backends.a1.A1Backend` can tell a fresh one from a repeat: a reading that
stops advancing for ``A1BackendConfig.arm_stale_steps`` steps is a ``SensorError``.
:class:`~player.backends.unitree_motor_bus.UnitreeArmBus` counts its complete exchanges
(a reply missing from any motor leaves the last reading, not advanced).
"""

from __future__ import annotations

import abc
import ipaddress
import select
import socket
import struct
import threading
import time
from dataclasses import dataclass

import numpy as np

N_ARM_JOINTS = 4  # arm_yaw, arm_pitch, arm_extend, arm_wrist (RobotModel order)

ARM_COMMAND_TAG = b"ARMC"
ARM_QUERY_TAG = b"ARMQ"
ARM_STATE_TAG = b"ARMS"
_COMMAND = struct.Struct(f"<4s{5 * N_ARM_JOINTS}f")  # 84 bytes
_STATE = struct.Struct(f"<4sI{3 * N_ARM_JOINTS}f")  # 56 bytes
ARM_COMMAND_SIZE = _COMMAND.size
ARM_STATE_SIZE = _STATE.size


@dataclass(frozen=True, slots=True)
class ArmReading:
    """What the arm's motors report.

    Attributes:
        q: (4,) [rad or m] encoder positions.
        dq: (4,) [rad/s or m/s] encoder rates.
        tau: (4,) [N m or N] torques (force, for the extension) the drivers applied.
        sequence: the reply's number on its bus (0 when the bus does not number replies).
    """

    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    sequence: int = 0


class ArmBus(abc.ABC):
    """The arm's four motors (``RobotModel.actuated_joint_names[12:]`` order)."""

    @abc.abstractmethod
    def send(
        self, q: np.ndarray, dq: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray
    ) -> None:
        """Send one period's command, each field (4,) in :class:`MotorCommand` units.

        Args:
            q: [rad or m] target positions.
            dq: [rad/s or m/s] target rates.
            kp: [N m / rad or N / m] position gains.
            kd: [N m s / rad or N s / m] rate gains.
            tau: [N m or N] feed-forward torques (force).
        """

    @abc.abstractmethod
    def request(self) -> None:
        """Ask the motors for their state without commanding them."""

    @abc.abstractmethod
    def read(self, timeout: float = 0.0) -> ArmReading | None:
        """The newest reading received, waiting up to ``timeout`` [s] if none came yet.

        Returns:
            The reading, or ``None`` if the motors have never answered.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the bus; safe to call more than once."""


class LoopbackArmBus(ArmBus):
    """An in-process arm bus: the controller's side and the (fake) motors' side in one.

    Thread-safe: the motors' side may run in another thread (an emulator).

    Attributes:
        sent: commands sent.
        requests: state requests.
    """

    def __init__(self) -> None:
        self._lock = threading.Condition()
        self._command: np.ndarray | None = None
        self._reading: ArmReading | None = None
        self.sent = 0
        self.requests = 0

    def send(
        self, q: np.ndarray, dq: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray
    ) -> None:
        command = np.array((q, dq, kp, kd, tau), dtype=float)
        with self._lock:
            self._command = command
            self.sent += 1

    def request(self) -> None:
        with self._lock:
            self.requests += 1

    def read(self, timeout: float = 0.0) -> ArmReading | None:
        with self._lock:
            if self._reading is None and timeout > 0.0:
                self._lock.wait_for(lambda: self._reading is not None, timeout)
            return self._reading

    # ------------------------------------------------------------- the motors' side
    def command(self) -> np.ndarray | None:
        """The last command sent, (5, 4): rows q, dq, kp, kd, tau; ``None`` before any."""
        with self._lock:
            return None if self._command is None else self._command.copy()

    def publish(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, sequence: int = 0) -> None:
        """Report the motors' state (each (4,), :class:`ArmReading` units)."""
        reading = ArmReading(
            np.array(q, dtype=float),
            np.array(dq, dtype=float),
            np.array(tau, dtype=float),
            sequence,
        )
        with self._lock:
            self._reading = reading
            self._lock.notify_all()


# --------------------------------------------------------- the emulator's arm message
def encode_arm_command(command: np.ndarray) -> bytes:
    """The 84-byte command message of ``command`` (5, 4): rows q, dq, kp, kd, tau."""
    return _COMMAND.pack(ARM_COMMAND_TAG, *np.asarray(command, dtype=float).reshape(-1))


def decode_arm_command(packet: bytes | bytearray | memoryview) -> np.ndarray:
    """The (5, 4) command (rows q, dq, kp, kd, tau) of an 84-byte command message.

    Raises:
        ValueError: not a command message.
    """
    if len(packet) != ARM_COMMAND_SIZE or bytes(packet[:4]) != ARM_COMMAND_TAG:
        raise ValueError(f"not an arm command: {len(packet)} bytes")
    return np.array(_COMMAND.unpack(packet)[1:], dtype=float).reshape(5, N_ARM_JOINTS)


def encode_arm_state(q: np.ndarray, dq: np.ndarray, tau: np.ndarray, sequence: int) -> bytes:
    """The 56-byte state message (each field (4,), :class:`ArmReading` units)."""
    values = np.concatenate((q, dq, tau)).astype(float)
    return _STATE.pack(ARM_STATE_TAG, sequence & 0xFFFFFFFF, *values)


def decode_arm_state(packet: bytes | bytearray | memoryview) -> ArmReading:
    """The reading of a 56-byte state message.

    Raises:
        ValueError: not a state message.
    """
    if len(packet) != ARM_STATE_SIZE or bytes(packet[:4]) != ARM_STATE_TAG:
        raise ValueError(f"not an arm state: {len(packet)} bytes")
    _, sequence, *values = _STATE.unpack(packet)
    q, dq, tau = np.array(values, dtype=float).reshape(3, N_ARM_JOINTS)
    return ArmReading(q, dq, tau, sequence)


def check_loopback(address: str) -> str:
    """``address`` if it is an IPv4 loopback address (127.0.0.0/8), else ``ValueError``."""
    try:
        parsed = ipaddress.ip_address(address)
    except ValueError:
        raise ValueError(f"{address!r} is not an IP address (loopback 127.x.x.x needed)") from None
    if parsed.version != 4 or not parsed.is_loopback:
        raise ValueError(f"{address}: not a loopback address (127.0.0.0/8)")
    return address


class EmulatorArmBus(ArmBus):
    """The arm of ``python -m player emulate``: the private message on its UDP port.

    Args:
        emulator_address: (host, port) of the emulator; the host must be loopback.

    Attributes:
        sent: command and query messages sent.
        received: state messages accepted.
        rejected: datagrams refused (another sender, or not a state message).
    """

    def __init__(self, emulator_address: tuple[str, int]) -> None:
        host, port = emulator_address
        self._peer = (check_loopback(host), int(port))
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind((host, 0))
        self._socket.setblocking(False)
        self._buffer = bytearray(512)
        self._reading: ArmReading | None = None
        self._closed = False
        self.sent = self.received = self.rejected = 0

    @property
    def local_address(self) -> tuple[str, int]:
        """(host, port) the bus sends from and listens on."""
        host, port = self._socket.getsockname()
        return str(host), int(port)

    def send(
        self, q: np.ndarray, dq: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray
    ) -> None:
        values = np.concatenate((q, dq, kp, kd, tau))
        self._socket.sendto(_COMMAND.pack(ARM_COMMAND_TAG, *values), self._peer)
        self.sent += 1

    def request(self) -> None:
        self._socket.sendto(ARM_QUERY_TAG, self._peer)
        self.sent += 1

    def read(self, timeout: float = 0.0) -> ArmReading | None:
        self._drain()
        deadline = time.perf_counter() + timeout
        while self._reading is None:
            remaining = deadline - time.perf_counter()
            if remaining <= 0.0 or not select.select([self._socket], [], [], remaining)[0]:
                break
            self._drain()
        return self._reading

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._socket.close()

    def _drain(self) -> None:
        """Read every datagram waiting; keep the newest state message from the emulator."""
        buffer = memoryview(self._buffer)
        while True:
            try:
                size, sender = self._socket.recvfrom_into(self._buffer)
            except BlockingIOError:
                return
            if sender != self._peer:
                self.rejected += 1
                continue
            try:
                self._reading = decode_arm_state(buffer[:size])
            except ValueError:
                self.rejected += 1
                continue
            self.received += 1
