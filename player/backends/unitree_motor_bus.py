"""The roller arm on Unitree A1 actuators over RS-485: the frames, and the bus.

Source of the frames: ``include/unitreeMotor/include/motor_msg_A1B1.h`` of
``unitreerobotics/unitree_actuator_sdk`` (commit ``5b79a42``), ``#pragma pack(1)``,
little-endian. The SDK's packing code is closed (``libUnitreeMotorSDK``); the fixed-point
scales are the header's own comments:

==================  =====  ==============================================================
frame               bytes  layout (offset: field)
==================  =====  ==============================================================
command (to motor)  34     0 start 0xFE 0xEE, 2 motor id, 3 reserved; 4 mode, 5 ModifyBit,
                           6 ReadBit, 7 reserved, 8 Modify u32; 12 T i16 (x256 N m),
                           14 W i16 (x128 rad/s), 16 Pos i32 (x16384/2pi rad), 20 K_P i16
                           (x2048), 22 K_W i16 (x1024), 24 LowHz index u8, 25 LowHz byte
                           u8, 26 Res u32; 30 CRC u32
state (from motor)  78     0 the same head; 4 mode, 5 ReadBit, 6 Temp i8 [C], 7 MError,
                           8 Read u32, 12 T i16 (x256), 14 W i16 (x128), 16 LW f32, 20
                           W2 i16, 22 LW2 f32, 26 Acc i16, 28 OutAcc i16, 30 Pos i32, 34
                           Pos2 i32, 38 gyro[3] i16, 44 acc[3] i16, 50 Fgyro[3], 56
                           Facc[3], 62 Fmag[3] i16, 68 Ftemp u8, 69 Force16 i16, 71
                           Force8 i8, 72 FError u8, 73 Res i8; 74 CRC u32
==================  =====  ==============================================================

Every field is the *rotor's* (the SDK's README: "the commands are all for the rotor
side"); the A1 actuator's planetary gear is 9.1:1 (:data:`GEAR_RATIO`). What stays a
belief until a bench motor confirms it, each in one named constant:

- the CRC: the SDK's ``crc32_core`` (``include/crc/crc32.h``, the legs' too:
  :func:`~player.backends.a1_codec.crc32_core`) over the ``(size >> 2) - 1`` whole words
  before the CRC field, as the legs' packets (7 words of a command, 18 of a state);
- the gains' units: Unitree's ``example_a1_motor_output.cpp`` converts the output side's
  kp and kd into the SDK's rotor ``kp = kp_out / r^2 / 26.07`` and
  ``kd = kd_out / r^2 * 100`` ("magic numbers for the A1 and B1 motor", its README),
  before the header's x2048 and x1024 (:data:`KP_MAGIC`, :data:`KD_MAGIC`);
- the modes: 10 is FOC (closed-loop, the law ``T + K_P (Pos - q) + K_W (W - dq)``), 0 is
  stop (``queryMotorMode`` of the closed library; 10 is also the legs' servo mode);
- the lead screw of the extension: one A1 actuator turning a screw of lead
  :data:`LEAD` (0.03 m per output turn: the model's 0.1 m/s at the actuator's 21 rad/s).

Timing: a command and its reply are 112 bytes, 233 us at the A1 actuator's 4.8 Mbaud; the
four joints on one bus take 0.93 ms, too close to a 1 ms period. Two buses (yaw + pitch,
extension + wrist), each its own USB-RS485 adapter, take 0.47 ms each and run side by
side: :class:`UnitreeArmBus` takes one serial port per joint and groups joints that share
one.

The serial ports are ``pyserial``'s (``serial.Serial``), imported when the bus opens; it is
not a dependency of the project. The tests drive the bus through a stand-in port that
answers like a motor.
"""

from __future__ import annotations

import importlib
import math
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from player.backends.a1_codec import crc32_core
from player.backends.arm_bus import N_ARM_JOINTS, ArmBus, ArmReading
from player.exceptions import BackendError

GEAR_RATIO = 9.1  # [-] rotor turns per output turn of the A1 actuator
KP_MAGIC = 26.07  # [-] the SDK's kp (rotor) = kp_out / r^2 / KP_MAGIC (Unitree's example)
KD_MAGIC = 100.0  # [-] the SDK's kd (rotor) = kd_out / r^2 * KD_MAGIC
LEAD = 0.03  # [m] of extension per output turn of the arm's lead screw
BAUD_RATE = 4_800_000  # [baud] the A1 actuator's RS-485 (unitreeMotor.h)
MODE_FOC = 10  # closed loop: T + K_P (Pos - q) + K_W (W - dq)
MODE_STOP = 0  # no torque
HEAD = b"\xfe\xee"
COMMAND = struct.Struct("<2sBB BBBB I hhi hh BB I I")
STATE = struct.Struct("<2sBB BBbB I hhf hfhh ii 3h3h 3h3h3h BhbBb I")
assert COMMAND.size == 34 and STATE.size == 78
_COMMAND_CRC_WORDS = (COMMAND.size >> 2) - 1  # 7: bytes 0..27
_STATE_CRC_WORDS = (STATE.size >> 2) - 1  # 18: bytes 0..71
_Q15 = (-32768, 32767)
_I32 = (-(2**31), 2**31 - 1)
POS_SCALE = 16384.0 / (2.0 * math.pi)  # [counts per rotor radian]


@dataclass(frozen=True, slots=True)
class MotorState:
    """One motor's reply, on the output side (joint units, rad or m and their rates).

    Attributes:
        motor_id: the motor's id on its bus.
        mode: its mode.
        temperature: [C].
        error: its error flags (0: none).
        q: [rad or m] output position (motor zero: the joint's zero is added by the bus).
        dq: [rad/s or m/s] output rate.
        tau: [N m or N] output torque (force, on the lead screw).
    """

    motor_id: int
    mode: int
    temperature: int
    error: int
    q: float
    dq: float
    tau: float


@dataclass(frozen=True, slots=True)
class JointDrive:
    """How one arm joint maps onto its actuator.

    Attributes:
        motor_id: the actuator's id on its bus (0..14).
        port: its serial port (e.g. ``/dev/ttyUSB0``).
        travel: [rad or m] of joint motion per output radian (1 for a rotary joint,
            ``LEAD / 2 pi`` for the lead screw).
        direction: +1 or -1, the actuator's sense against the joint's axis.
        zero: [rad] the output angle at the joint's zero (from a calibration).
    """

    motor_id: int
    port: str
    travel: float = 1.0
    direction: float = 1.0
    zero: float = 0.0


def _clip(value: float, bounds: tuple[int, int]) -> int:
    return int(min(max(round(value), bounds[0]), bounds[1]))


def encode_command(
    motor_id: int, mode: int, q: float, dq: float, kp: float, kd: float, tau: float
) -> bytes:
    """One command frame, from output-side values of the *actuator* (rad, rad/s, N m,
    N m / rad, N m s / rad): the gear and the SDK's gain units applied, fixed point
    saturated, the CRC appended."""
    r = GEAR_RATIO
    raw = COMMAND.pack(
        HEAD, motor_id, 0,
        mode, 0xFF, 0, 0,  # ModifyBit 0xFF: modify nothing
        0,
        _clip(tau / r * 256.0, _Q15),
        _clip(dq * r * 128.0, _Q15),
        _clip(q * r * POS_SCALE, _I32),
        _clip(kp / (r * r) / KP_MAGIC * 2048.0, _Q15),
        _clip(kd / (r * r) * KD_MAGIC * 1024.0, _Q15),
        0, 0, 0,
        0,
    )  # fmt: skip
    crc = crc32_core(raw[: 4 * _COMMAND_CRC_WORDS])
    return raw[:-4] + crc.to_bytes(4, "little")


def decode_state(frame: bytes | bytearray | memoryview) -> MotorState:
    """One motor's state frame, on the output side of the actuator.

    Raises:
        BackendError: a frame of the wrong length, head or CRC (named).
    """
    if len(frame) != STATE.size:
        raise BackendError(f"A1 motor: a state of {len(frame)} bytes, not {STATE.size}")
    fields = STATE.unpack(frame)
    if fields[0] != HEAD:
        raise BackendError(f"A1 motor: a state whose head is {fields[0].hex()}, not feee")
    crc = crc32_core(bytes(frame[: 4 * _STATE_CRC_WORDS]))
    if crc != fields[-1]:
        raise BackendError(
            f"A1 motor {fields[1]}: bad CRC {fields[-1]:#010x} (computed {crc:#010x})"
        )
    r = GEAR_RATIO
    _, motor_id, _, mode, _, temperature, error, _, torque, speed = fields[:10]
    position = fields[15]
    return MotorState(
        motor_id, mode, temperature, error,
        q=position / POS_SCALE / r, dq=speed / 128.0 / r, tau=torque / 256.0 * r,
    )  # fmt: skip


class UnitreeArmBus(ArmBus):
    """The arm's four joints on Unitree A1 actuators, one serial command and reply per
    joint each period.

    Args:
        drives: the four joints' drives (``RobotModel`` order: yaw, pitch, extension,
            wrist).
        open_port: makes a serial port from its name (default: ``serial.Serial`` at
            :data:`BAUD_RATE`); tests pass a stand-in.
        timeout: [s] for one motor's reply.

    Raises:
        BackendError: not four drives, or a port that does not open (named).
    """

    def __init__(
        self,
        drives: Sequence[JointDrive],
        open_port: Callable[[str], Any] | None = None,
        timeout: float = 0.0005,
    ) -> None:
        if len(drives) != N_ARM_JOINTS:
            raise BackendError(
                f"UnitreeArmBus needs {N_ARM_JOINTS} joint drives, got {len(drives)}"
            )
        self.drives = tuple(drives)
        self.timeout = timeout
        opener = open_port or _serial_opener(timeout)
        self._ports: dict[str, Any] = {}
        try:
            for drive in self.drives:
                if drive.port not in self._ports:
                    self._ports[drive.port] = opener(drive.port)
        except Exception as error:  # serial.SerialException, OSError
            self.close()
            raise BackendError(f"UnitreeArmBus: cannot open {drive.port}: {error}") from None
        self._reading: ArmReading | None = None
        self.errors: dict[int, int] = {}  # motor id -> its last nonzero error flags
        self.missed_replies = 0

    def send(
        self, q: np.ndarray, dq: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray
    ) -> None:
        """Each joint's command in FOC mode; the replies become the next reading."""
        self._exchange(MODE_FOC, q, dq, kp, kd, tau)

    def request(self) -> None:
        """Each motor stopped (mode 0, no torque), for its state."""
        zeros = np.zeros(N_ARM_JOINTS)
        self._exchange(MODE_STOP, zeros, zeros, zeros, zeros, zeros)

    def read(self, timeout: float = 0.0) -> ArmReading | None:
        """The reading of the last exchange (the replies came within it)."""
        return self._reading

    def close(self) -> None:
        for port in getattr(self, "_ports", {}).values():
            port.close()
        self._ports = {}

    def _exchange(self, mode: int, q, dq, kp, kd, tau) -> None:  # noqa: ANN001 - (4,) arrays
        """Joint units -> each actuator's output side (travel, sense, zero) -> frames."""
        out = np.zeros((3, N_ARM_JOINTS))
        complete = True
        for j, drive in enumerate(self.drives):
            s, k = drive.direction, drive.travel  # joint = zero-corrected output * s * k
            frame = encode_command(
                drive.motor_id, mode,
                q=drive.zero + s * float(q[j]) / k,
                dq=s * float(dq[j]) / k,
                kp=float(kp[j]) * k * k,
                kd=float(kd[j]) * k * k,
                tau=s * float(tau[j]) * k,
            )  # fmt: skip
            port = self._ports[drive.port]
            port.write(frame)
            reply = port.read(STATE.size)
            if len(reply) != STATE.size:  # every joint still gets its command
                self.missed_replies += 1
                complete = False
                continue
            state = decode_state(reply)
            if state.motor_id != drive.motor_id:
                raise BackendError(
                    f"A1 motor {drive.motor_id} on {drive.port}: the reply came from motor "
                    f"{state.motor_id}"
                )
            if state.error:
                self.errors[state.motor_id] = state.error
            out[:, j] = (
                s * (state.q - drive.zero) * k,
                s * state.dq * k,
                s * state.tau / k,
            )
        if not complete:
            return  # no new reading this period: the last one stands (stale)
        previous = self._reading.sequence if self._reading is not None else 0
        self._reading = ArmReading(out[0], out[1], out[2], previous + 1)


def _serial_opener(timeout: float) -> Callable[[str], Any]:
    def open_port(name: str) -> Any:
        try:
            serial = importlib.import_module("serial")
        except ImportError as error:
            raise BackendError(
                f"UnitreeArmBus needs pyserial (pip install pyserial): {error}"
            ) from None
        return serial.Serial(name, BAUD_RATE, timeout=timeout)

    return open_port


def default_drives(yaw_pitch_port: str, extension_wrist_port: str) -> tuple[JointDrive, ...]:
    """The arm on two buses: yaw (id 0) and pitch (1) on one, the extension (0, through
    the lead screw) and the wrist (1) on the other; senses and zeros from a calibration."""
    return (
        JointDrive(0, yaw_pitch_port),
        JointDrive(1, yaw_pitch_port),
        JointDrive(0, extension_wrist_port, travel=LEAD / (2.0 * math.pi)),
        JointDrive(1, extension_wrist_port),
    )
