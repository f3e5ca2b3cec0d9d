"""The A1's low-level UDP packets (``LowCmd`` down, ``LowState`` up) as bytes: a pure codec.

No socket here: this module only turns packets into frozen messages and back, checks what
it receives (length, CRC, level flag) and counts what it rejects. A real-robot backend and
a loopback emulator send and receive the bytes.

Source of the layout: ``include/unitree_legged_sdk/comm.h`` of
``unitreerobotics/unitree_legged_sdk``, tag ``v3.3.1`` (commit
``20929b54030c0d8ca4e7ac49ec2a02c447cb9fcd``, 2021-10-08, the A1 + Aliengo release). The
``LowCmd``/``LowState`` structs are identical in every A1 tag (``v3.2``, ``v3.3``,
``v3.3.1``, ``3.3.3``, ``3.3.4`` = commit ``597a66afa30e56fcf4979cc5ab74133d34a08e7f``);
tag ``v3.3.2`` despite its name is a Go1 release (its README says v3.4, Go1 only) with a
different ``LowCmd``. The structs are ``#pragma pack(1)``, little-endian (x86 and ARM):

=========  ======  =====================================================================
struct     bytes   layout (offset: field)
=========  ======  =====================================================================
MotorCmd   33      0 mode u8, 1 q, 5 dq, 9 tau, 13 Kp, 17 Kd (f32), 21 reserve[3] u32
MotorState 38      0 mode u8, 1 q, dq, ddq, tauEst, q_raw, dq_raw, ddq_raw (f32),
                   29 temperature i8, 30 reserve[2] u32
IMU        53      0 quaternion[4] (w, x, y, z), 16 gyroscope[3], 28 accelerometer[3],
                   40 rpy[3] (f32), 52 temperature i8
LowCmd     730     0 levelFlag u8, 1 commVersion u16, 3 robotID u16, 5 SN u32,
                   9 bandWidth u8, 10 motorCmd[20], 670 led[4] (r, g, b u8),
                   682 wirelessRemote[40], 722 reserve u32, 726 crc u32
LowState   891     0 the same 10-byte header, 10 imu, 63 motorState[20],
                   823 footForce[4] i16, 831 footForceEst[4] i16, 839 tick u32,
                   843 wirelessRemote[40], 883 reserve u32, 887 crc u32
=========  ======  =====================================================================

The transport library is closed, so the CRC is a belief, not a fact: :func:`crc32_core`,
the word-wise CRC-32 that Unitree publishes for its other robots and motors, over the
``(sizeof >> 2) - 1`` whole 32-bit words before the ``crc`` field (181 words = 724 bytes
of a ``LowCmd``, 221 words = 884 bytes of a ``LowState``: the last 2 and 3 bytes of
``reserve`` are not covered). No public A1 capture confirms it; ``docs/a1_protocol.md``
says what is known and what is not.

Motor slots are the SDK's (``quadruped.h``): legs FR, FL, RR, RL, three joints each (0 hip,
1 thigh, 2 calf) in slots 0..11; slots 12..19 are unused on an A1. The model's order is
FL, FR, RL, RR: index with :data:`MODEL_LEG_TO_SDK_MOTOR`.
"""

from __future__ import annotations

import enum
import operator
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from player.exceptions import BackendError

# ----------------------------------------------------------------- vendor constants
# comm.h (v3.3.1)
HIGHLEVEL = 0x00  # levelFlag of the high-level (sport mode) packets
LOWLEVEL = 0xFF  # levelFlag of the low-level packets, the only one this codec accepts
POS_STOP_F = 2.146e9  # [rad] PosStopF: a motor q that tells the driver "no position loop"
VEL_STOP_F = 16000.0  # [rad/s] VelStopF: a motor dq that tells the driver "no rate loop"
# Motor modes: not in the A1's comm.h; the Go1 branch's comm.h (commit 4539a6c) says
# "Servo : 0x0A, Damping : 0x00", and A1 controllers (unitree_guide, ros_to_real) send 10.
MOTOR_MODE_SERVO = 0x0A  # closed-loop servo: the driver runs tau + Kp (q - q_m) + Kd (dq - dq_m)
MOTOR_MODE_DAMPING = 0x00  # Go1 header; unconfirmed for the A1
# udp.h (v3.3.1): UDP_CLIENT_PORT, UDP_SERVER_PORT, UDP_SERVER_IP_BASIC (low level)
UDP_LOCAL_PORT = 8080
UDP_ROBOT_PORT = 8007
UDP_ROBOT_IP = "192.168.123.10"
# a1_const.h (v3.3.1): the vendor's joint limits [rad] (the URDF's are the exact degrees:
# hip +-46, thigh -60..240, calf -154.5..-52.5, so these are rounded, hip slightly inward)
A1_HIP_MAX = 0.802
A1_HIP_MIN = -0.802
A1_THIGH_MAX = 4.19
A1_THIGH_MIN = -1.05
A1_CALF_MAX = -0.916
A1_CALF_MIN = -2.7

# ----------------------------------------------------------------------- motor slots
N_MOTORS = 20  # motor slots in a packet
SDK_LEG_INDEX = {"FR": 0, "FL": 1, "RR": 2, "RL": 3}  # quadruped.h FR_, FL_, RR_, RL_
SDK_MOTOR_NAMES = tuple(f"{leg}_{joint}" for leg in SDK_LEG_INDEX for joint in range(3))
MODEL_LEG_JOINT_NAMES = tuple(
    f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")
)  # = RobotModel.actuated_joint_names[:12] (models.robot_description.LEG_NAMES order)
# The SDK motor slot of each model leg joint: FL_hip -> FL_0 = 3, ..., RR_calf -> RR_2 = 8.
# It is its own inverse. A tuple indexes a numpy array as a multi-index: write
# ``q_sdk[list(MODEL_LEG_TO_SDK_MOTOR)] = q_model[:12]``,
# ``q_model[:12] = q_sdk[list(MODEL_LEG_TO_SDK_MOTOR)]``.
MODEL_LEG_TO_SDK_MOTOR: tuple[int, ...] = (3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8)


# ---------------------------------------------------------------------- the layouts
class _CStruct(NamedTuple):
    """One packed C struct as a ``struct`` format body (no byte order) and a numpy dtype."""

    body: str
    dtype: np.dtype


_NUMPY_CODE = {"B": "u1", "b": "i1", "H": "<u2", "h": "<i2", "I": "<u4", "f": "<f4"}


def _c_struct(*fields: tuple[str, str | _CStruct, int]) -> _CStruct:
    """The layout of a packed struct of ``(C name, struct code or struct, count)`` fields."""
    body: list[str] = []
    dtype: list[tuple[str, object] | tuple[str, object, tuple[int]]] = []
    for name, member, count in fields:
        if isinstance(member, str):
            body.append(f"{count}{member}" if count > 1 else member)
            np_type: object = _NUMPY_CODE[member]
        else:
            body.append(member.body * count)
            np_type = member.dtype
        dtype.append((name, np_type, (count,)) if count > 1 else (name, np_type))
    return _CStruct("".join(body), np.dtype(dtype))


_HEADER = (
    ("levelFlag", "B", 1),
    ("commVersion", "H", 1),
    ("robotID", "H", 1),
    ("SN", "I", 1),
    ("bandWidth", "B", 1),
)
_MOTOR_CMD = _c_struct(
    ("mode", "B", 1),
    ("q", "f", 1),
    ("dq", "f", 1),
    ("tau", "f", 1),
    ("Kp", "f", 1),
    ("Kd", "f", 1),
    ("reserve", "I", 3),
)
_MOTOR_STATE = _c_struct(
    ("mode", "B", 1),
    ("q", "f", 1),
    ("dq", "f", 1),
    ("ddq", "f", 1),
    ("tauEst", "f", 1),
    ("q_raw", "f", 1),
    ("dq_raw", "f", 1),
    ("ddq_raw", "f", 1),
    ("temperature", "b", 1),
    ("reserve", "I", 2),
)
_IMU = _c_struct(
    ("quaternion", "f", 4),
    ("gyroscope", "f", 3),
    ("accelerometer", "f", 3),
    ("rpy", "f", 3),
    ("temperature", "b", 1),
)
_LED = _c_struct(("r", "B", 1), ("g", "B", 1), ("b", "B", 1))
_LOW_CMD = _c_struct(
    *_HEADER,
    ("motorCmd", _MOTOR_CMD, N_MOTORS),
    ("led", _LED, 4),
    ("wirelessRemote", "B", 40),
    ("reserve", "I", 1),
    ("crc", "I", 1),
)
_LOW_STATE = _c_struct(
    *_HEADER,
    ("imu", _IMU, 1),
    ("motorState", _MOTOR_STATE, N_MOTORS),
    ("footForce", "h", 4),
    ("footForceEst", "h", 4),
    ("tick", "I", 1),
    ("wirelessRemote", "B", 40),
    ("reserve", "I", 1),
    ("crc", "I", 1),
)

MOTOR_CMD = struct.Struct("<" + _MOTOR_CMD.body)
MOTOR_STATE = struct.Struct("<" + _MOTOR_STATE.body)
IMU = struct.Struct("<" + _IMU.body)
LED = struct.Struct("<" + _LED.body)
LOW_CMD = struct.Struct("<" + _LOW_CMD.body)
LOW_STATE = struct.Struct("<" + _LOW_STATE.body)
LOW_CMD_DTYPE = _LOW_CMD.dtype  # the same layout as numpy fields (comm.h names), for speed
LOW_STATE_DTYPE = _LOW_STATE.dtype


def _check_sizes() -> None:
    """Raise if a layout does not pack to the size comm.h gives it (caught at import)."""
    for name, packer, dtype, size in (
        ("MotorCmd", MOTOR_CMD, _MOTOR_CMD.dtype, 33),
        ("MotorState", MOTOR_STATE, _MOTOR_STATE.dtype, 38),
        ("IMU", IMU, _IMU.dtype, 53),
        ("LED", LED, _LED.dtype, 3),
        ("LowCmd", LOW_CMD, LOW_CMD_DTYPE, 730),
        ("LowState", LOW_STATE, LOW_STATE_DTYPE, 891),
    ):
        if packer.size != size or dtype.itemsize != size:
            raise RuntimeError(
                f"a1_codec: {name} packs to {packer.size} bytes (numpy {dtype.itemsize}), "
                f"comm.h v3.3.1 says {size}"
            )


_check_sizes()


def _field_offset(dtype: np.dtype, *path: str) -> int:
    """[bytes] offset of a (nested) field, e.g. ``("motorState", "q")``, in a layout."""
    offset = 0
    for name in path:
        if dtype.fields is None:
            raise KeyError(name)
        field_dtype, field_offset = dtype.fields[name][:2]
        offset += field_offset
        dtype = field_dtype.base  # the element of a sub-array
    return offset


def _float_run(cstruct: _CStruct, names: tuple[str, ...]) -> int:
    """The offset of fields that must be consecutive float32s (read as one block)."""
    start = end = _field_offset(cstruct.dtype, names[0])
    for name in names:
        field = cstruct.dtype[name]
        if _field_offset(cstruct.dtype, name) != end or field.base != np.dtype("<f4"):
            raise RuntimeError(f"a1_codec: {names} are not consecutive float32 fields")
        end += field.itemsize
    return start


_U32 = struct.Struct("<I")
_HEADER_STRUCT = struct.Struct("<" + "".join(code for _, code, _ in _HEADER))
_MOTOR_CMD_FLOATS = ("q", "dq", "tau", "Kp", "Kd")  # read and written as one (20, 5) block
_MOTOR_STATE_FLOATS = ("q", "dq", "ddq", "tauEst", "q_raw", "dq_raw", "ddq_raw")  # (20, 7)
_IMU_FLOATS = ("quaternion", "gyroscope", "accelerometer", "rpy")  # 13 float32
_IMU_SLICES = tuple(  # of the 13 floats: quaternion 0:4, gyroscope 4:7, ...
    slice(start // 4, (start + _IMU.dtype[name].itemsize) // 4)
    for name in _IMU_FLOATS
    for start in [_field_offset(_IMU.dtype, name) - _field_offset(_IMU.dtype, _IMU_FLOATS[0])]
)

# [bytes] offsets in the packets, all from the layouts above
_CMD_MOTORS = _field_offset(LOW_CMD_DTYPE, "motorCmd")  # 10
_CMD_MOTOR_MODE = _CMD_MOTORS + _field_offset(_MOTOR_CMD.dtype, "mode")
_CMD_MOTOR_FLOATS = _CMD_MOTORS + _float_run(_MOTOR_CMD, _MOTOR_CMD_FLOATS)
_CMD_LED = _field_offset(LOW_CMD_DTYPE, "led")  # 670
_CMD_REMOTE = _field_offset(LOW_CMD_DTYPE, "wirelessRemote")  # 682
_CMD_RESERVE = _field_offset(LOW_CMD_DTYPE, "reserve")  # 722
LOW_CMD_CRC_OFFSET = _field_offset(LOW_CMD_DTYPE, "crc")  # 726
_STATE_IMU = _field_offset(LOW_STATE_DTYPE, "imu")  # 10
_STATE_IMU_FLOATS = _STATE_IMU + _float_run(_IMU, _IMU_FLOATS)
_STATE_IMU_TEMPERATURE = _STATE_IMU + _field_offset(_IMU.dtype, "temperature")  # 62
_STATE_MOTORS = _field_offset(LOW_STATE_DTYPE, "motorState")  # 63
_STATE_MOTOR_MODE = _STATE_MOTORS + _field_offset(_MOTOR_STATE.dtype, "mode")
_STATE_MOTOR_FLOATS = _STATE_MOTORS + _float_run(_MOTOR_STATE, _MOTOR_STATE_FLOATS)
_STATE_MOTOR_TEMPERATURE = _STATE_MOTORS + _field_offset(_MOTOR_STATE.dtype, "temperature")
_STATE_FOOT_FORCE = _field_offset(LOW_STATE_DTYPE, "footForce")  # 823, then footForceEst
_STATE_TICK = _field_offset(LOW_STATE_DTYPE, "tick")  # 839
_STATE_REMOTE = _field_offset(LOW_STATE_DTYPE, "wirelessRemote")  # 843
_STATE_RESERVE = _field_offset(LOW_STATE_DTYPE, "reserve")  # 883
LOW_STATE_CRC_OFFSET = _field_offset(LOW_STATE_DTYPE, "crc")  # 887
if _field_offset(LOW_STATE_DTYPE, "footForceEst") != _STATE_FOOT_FORCE + 8:
    raise RuntimeError("a1_codec: footForce and footForceEst are not adjacent")
LOW_CMD_CRC_WORDS = (LOW_CMD.size >> 2) - 1  # 181: crc32_core((uint32_t*)&cmd, (sizeof>>2)-1)
LOW_STATE_CRC_WORDS = (LOW_STATE.size >> 2) - 1  # 221
if LOW_CMD_CRC_WORDS != LOW_CMD_CRC_OFFSET // 4 or LOW_STATE_CRC_WORDS != LOW_STATE_CRC_OFFSET // 4:
    raise RuntimeError("a1_codec: the CRC does not cover exactly the whole words before it")

# ------------------------------------------------------------------------------ CRC
_BIT_REVERSED = bytes(int(f"{byte:08b}"[::-1], 2) for byte in range(256))


def crc32_core(words: bytes | bytearray | memoryview) -> int:
    """The SDK's ``crc32_core`` of whole little-endian 32-bit words (the belief: see docs).

    Polynomial 0x04C11DB7, initial value 0xFFFFFFFF, each word fed most significant bit
    first, no reflection, no final XOR (the STM32 CRC unit's CRC-32, fed words). This is the
    only CRC in the codec: change it here if a capture from a robot says otherwise.

    Computed with :func:`zlib.crc32`, the reflected form of the same polynomial: feeding a
    word MSB first to the plain CRC is feeding its bit-reversal LSB first to the reflected
    one, so each word is bit-reversed (byte order swapped, bits of each byte reversed), and
    so is the result; zlib's final XOR is undone. The tests check it bit by bit.

    Args:
        words: the bytes covered, a multiple of 4 long.

    Returns:
        The CRC, an unsigned 32-bit integer (stored little-endian in a packet).
    """
    if len(words) % 4:
        raise ValueError(f"crc32_core takes whole 32-bit words, got {len(words)} bytes")
    reversed_words = np.frombuffer(words, dtype="<u4").byteswap().tobytes()
    reflected = zlib.crc32(reversed_words.translate(_BIT_REVERSED)) ^ 0xFFFFFFFF
    return int.from_bytes(reflected.to_bytes(4, "little").translate(_BIT_REVERSED), "big")


# ------------------------------------------------------------------------- rejection
class RejectReason(enum.StrEnum):
    """Why a received packet was rejected."""

    LENGTH = "length"
    CRC = "crc"
    LEVEL_FLAG = "level_flag"


class PacketError(BackendError):
    """A received packet is unusable; ``reason`` says why and the message gives the numbers.

    Attributes:
        reason: the reject reason code.
    """

    def __init__(self, reason: RejectReason, message: str) -> None:
        super().__init__(message)
        self.reason = reason


# -------------------------------------------------------------------------- messages
def _shape_error(owner: str, message: object, shapes: Mapping[str, tuple[int, ...]]) -> Exception:
    """The error naming the first field of ``message`` that is not as it should be."""
    for name, shape in shapes.items():
        value = getattr(message, name)
        if not isinstance(value, np.ndarray):
            return TypeError(f"{owner}.{name} is a {type(value).__name__}, not a numpy array")
        if value.shape != shape:
            return ValueError(f"{owner}.{name} has shape {value.shape}, expected {shape}")
    return ValueError(f"{owner}.wireless_remote must be 40 bytes")


_LOW_CMD_SHAPES = {
    "mode": (N_MOTORS,),
    "q": (N_MOTORS,),
    "dq": (N_MOTORS,),
    "tau": (N_MOTORS,),
    "kp": (N_MOTORS,),
    "kd": (N_MOTORS,),
    "led": (4, 3),
}
_LOW_STATE_SHAPES = {
    "imu_quaternion": (4,),
    "imu_gyroscope": (3,),
    "imu_accelerometer": (3,),
    "imu_rpy": (3,),
    "motor_mode": (N_MOTORS,),
    "q": (N_MOTORS,),
    "dq": (N_MOTORS,),
    "ddq": (N_MOTORS,),
    "tau_est": (N_MOTORS,),
    "q_raw": (N_MOTORS,),
    "dq_raw": (N_MOTORS,),
    "ddq_raw": (N_MOTORS,),
    "motor_temperature": (N_MOTORS,),
    "foot_force": (4,),
    "foot_force_est": (4,),
}
_LOW_CMD_SHAPE_TUPLE = tuple(_LOW_CMD_SHAPES.values())
_LOW_STATE_SHAPE_TUPLE = tuple(_LOW_STATE_SHAPES.values())
_LOW_CMD_ARRAYS = operator.attrgetter(*_LOW_CMD_SHAPES)
_LOW_STATE_ARRAYS = operator.attrgetter(*_LOW_STATE_SHAPES)


@dataclass(frozen=True, slots=True)
class LowCmd:
    """A low-level command packet, decoded: one set point per motor slot (SDK order).

    Each motor's driver applies ``tau + kp (q - q_m) + kd (dq - dq_m)`` in servo mode.

    Attributes:
        mode: (20,) uint8 motor modes (:data:`MOTOR_MODE_SERVO`, ...).
        q: (20,) [rad] target positions (:data:`POS_STOP_F`: no position loop).
        dq: (20,) [rad/s] target rates (:data:`VEL_STOP_F`: no rate loop).
        tau: (20,) [N m] feed-forward torques.
        kp: (20,) [N m / rad] position gains (``Kp``).
        kd: (20,) [N m s / rad] rate gains (``Kd``).
        led: (4, 3) uint8 foot LED r, g, b (0..255).
        wireless_remote: the 40 raw bytes of the remote's state (not decoded).
        level_flag: :data:`LOWLEVEL` (0xff) for a low-level packet.
        comm_version: header ``commVersion``.
        robot_id: header ``robotID``.
        sn: header ``SN``.
        band_width: header ``bandWidth``.
        reserve: the ``reserve`` word before the CRC.
    """

    mode: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    led: np.ndarray
    wireless_remote: bytes = bytes(40)
    level_flag: int = LOWLEVEL
    comm_version: int = 0
    robot_id: int = 0
    sn: int = 0
    band_width: int = 0
    reserve: int = 0

    def __post_init__(self) -> None:
        try:
            shapes = tuple(array.shape for array in _LOW_CMD_ARRAYS(self))
        except AttributeError:
            shapes = ()
        if shapes != _LOW_CMD_SHAPE_TUPLE or len(self.wireless_remote) != 40:
            raise _shape_error("LowCmd", self, _LOW_CMD_SHAPES)

    @classmethod
    def zeros(cls) -> LowCmd:
        """The all-zero low-level command (mode 0, no gains, no torque), level flag 0xff."""
        return cls(
            mode=np.zeros(N_MOTORS, np.uint8),
            q=np.zeros(N_MOTORS),
            dq=np.zeros(N_MOTORS),
            tau=np.zeros(N_MOTORS),
            kp=np.zeros(N_MOTORS),
            kd=np.zeros(N_MOTORS),
            led=np.zeros((4, 3), np.uint8),
        )


@dataclass(frozen=True, slots=True)
class LowState:
    """A low-level state packet, decoded (motor arrays in SDK slot order).

    Attributes:
        imu_quaternion: (4,) base orientation (w, x, y, z) from the IMU's filter, as the
            SDK sends it (``player.messages.ImuReading`` is x, y, z, w).
        imu_gyroscope: (3,) [rad/s] angular velocity, raw.
        imu_accelerometer: (3,) [m/s^2] specific force, raw.
        imu_rpy: (3,) [rad] roll, pitch, yaw from the IMU's filter.
        imu_temperature: [deg C] IMU temperature.
        motor_mode: (20,) uint8 each motor's working mode.
        q: (20,) [rad] joint positions.
        dq: (20,) [rad/s] joint rates.
        ddq: (20,) [rad/s^2] joint accelerations.
        tau_est: (20,) [N m] estimated output torques (``tauEst``).
        q_raw: (20,) [rad] unfiltered positions.
        dq_raw: (20,) [rad/s] unfiltered rates.
        ddq_raw: (20,) [rad/s^2] unfiltered accelerations.
        motor_temperature: (20,) int8 [deg C] motor temperatures.
        foot_force: (4,) int16 foot force sensors, raw units, SDK leg order FR, FL, RR, RL.
        foot_force_est: (4,) int16 estimated foot forces, same order.
        tick: [us] the motion controller's clock.
        wireless_remote: the 40 raw bytes of the remote's state (not decoded).
        level_flag: :data:`LOWLEVEL` (0xff) for a low-level packet.
        comm_version: header ``commVersion``.
        robot_id: header ``robotID``.
        sn: header ``SN``.
        band_width: header ``bandWidth``.
        reserve: the ``reserve`` word before the CRC.
    """

    imu_quaternion: np.ndarray
    imu_gyroscope: np.ndarray
    imu_accelerometer: np.ndarray
    imu_rpy: np.ndarray
    imu_temperature: int
    motor_mode: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau_est: np.ndarray
    q_raw: np.ndarray
    dq_raw: np.ndarray
    ddq_raw: np.ndarray
    motor_temperature: np.ndarray
    foot_force: np.ndarray
    foot_force_est: np.ndarray
    tick: int
    wireless_remote: bytes = bytes(40)
    level_flag: int = LOWLEVEL
    comm_version: int = 0
    robot_id: int = 0
    sn: int = 0
    band_width: int = 0
    reserve: int = 0

    def __post_init__(self) -> None:
        try:
            shapes = tuple(array.shape for array in _LOW_STATE_ARRAYS(self))
        except AttributeError:
            shapes = ()
        if shapes != _LOW_STATE_SHAPE_TUPLE or len(self.wireless_remote) != 40:
            raise _shape_error("LowState", self, _LOW_STATE_SHAPES)

    @classmethod
    def zeros(cls) -> LowState:
        """The all-zero low-level state (identity quaternion), level flag 0xff."""
        motors = np.zeros((7, N_MOTORS))
        return cls(
            imu_quaternion=np.array([1.0, 0.0, 0.0, 0.0]),
            imu_gyroscope=np.zeros(3),
            imu_accelerometer=np.zeros(3),
            imu_rpy=np.zeros(3),
            imu_temperature=0,
            motor_mode=np.zeros(N_MOTORS, np.uint8),
            q=motors[0],
            dq=motors[1],
            ddq=motors[2],
            tau_est=motors[3],
            q_raw=motors[4],
            dq_raw=motors[5],
            ddq_raw=motors[6],
            motor_temperature=np.zeros(N_MOTORS, np.int8),
            foot_force=np.zeros(4, np.int16),
            foot_force_est=np.zeros(4, np.int16),
            tick=0,
        )


# --------------------------------------------------------------- encoding, decoding
# Each packet is read and written through numpy views at the layout's offsets: the motor
# fields are columns of stride sizeof(MotorCmd) = 33 or sizeof(MotorState) = 38 bytes.
Packet = bytes | bytearray | memoryview


def _view(
    packet: Packet, dtype: str, offset: int, shape: tuple[int, ...], stride: int
) -> np.ndarray:
    """A numpy view of ``shape`` items in ``packet``, the first axis ``stride`` bytes apart."""
    strides = (stride,) if len(shape) == 1 else (stride, np.dtype(dtype).itemsize)
    return np.ndarray(shape, dtype, buffer=packet, offset=offset, strides=strides)


def _header(message: LowCmd | LowState) -> tuple[int, int, int, int, int]:
    return (
        message.level_flag,
        message.comm_version,
        message.robot_id,
        message.sn,
        message.band_width,
    )


def _seal(raw: bytearray, crc_words: int, crc_offset: int) -> bytes:
    """Fill in the CRC of a packet being built and return its bytes."""
    _U32.pack_into(raw, crc_offset, crc32_core(memoryview(raw)[: 4 * crc_words]))
    return bytes(raw)


def encode_low_cmd(cmd: LowCmd) -> bytes:
    """The 730-byte packet of a low-level command, its CRC filled in.

    Float fields are rounded to float32; the motors' ``reserve`` words are sent as 0.
    """
    raw = bytearray(LOW_CMD.size)
    _HEADER_STRUCT.pack_into(raw, 0, *_header(cmd))
    _view(raw, "u1", _CMD_MOTOR_MODE, (N_MOTORS,), MOTOR_CMD.size)[:] = cmd.mode
    floats = _view(raw, "<f4", _CMD_MOTOR_FLOATS, (N_MOTORS, 5), MOTOR_CMD.size)
    floats.T[:] = (cmd.q, cmd.dq, cmd.tau, cmd.kp, cmd.kd)
    _view(raw, "u1", _CMD_LED, (12,), 1)[:] = cmd.led.reshape(12)
    raw[_CMD_REMOTE : _CMD_REMOTE + 40] = cmd.wireless_remote
    _U32.pack_into(raw, _CMD_RESERVE, cmd.reserve)
    return _seal(raw, LOW_CMD_CRC_WORDS, LOW_CMD_CRC_OFFSET)


def encode_low_state(state: LowState) -> bytes:
    """The 891-byte packet of a low-level state (the robot's side, for an emulator).

    Float fields are rounded to float32; the motors' ``reserve`` words are sent as 0.
    """
    raw = bytearray(LOW_STATE.size)
    _HEADER_STRUCT.pack_into(raw, 0, *_header(state))
    imu = (state.imu_quaternion, state.imu_gyroscope, state.imu_accelerometer, state.imu_rpy)
    _view(raw, "<f4", _STATE_IMU_FLOATS, (13,), 4)[:] = np.concatenate(imu)
    struct.pack_into("<b", raw, _STATE_IMU_TEMPERATURE, state.imu_temperature)
    _view(raw, "u1", _STATE_MOTOR_MODE, (N_MOTORS,), MOTOR_STATE.size)[:] = state.motor_mode
    floats = _view(raw, "<f4", _STATE_MOTOR_FLOATS, (N_MOTORS, 7), MOTOR_STATE.size)
    floats.T[:] = (
        state.q,
        state.dq,
        state.ddq,
        state.tau_est,
        state.q_raw,
        state.dq_raw,
        state.ddq_raw,
    )
    temperature = _view(raw, "i1", _STATE_MOTOR_TEMPERATURE, (N_MOTORS,), MOTOR_STATE.size)
    temperature[:] = state.motor_temperature
    forces = _view(raw, "<i2", _STATE_FOOT_FORCE, (8,), 2)
    forces[:4] = state.foot_force
    forces[4:] = state.foot_force_est
    _U32.pack_into(raw, _STATE_TICK, state.tick)
    raw[_STATE_REMOTE : _STATE_REMOTE + 40] = state.wireless_remote
    _U32.pack_into(raw, _STATE_RESERVE, state.reserve)
    return _seal(raw, LOW_STATE_CRC_WORDS, LOW_STATE_CRC_OFFSET)


def _check(
    packet: Packet, size: int, crc_words: int, crc_offset: int, what: str, verify_crc: bool
) -> tuple[int, int, int, int, int]:
    """The packet's header fields after the length, CRC and level flag checks."""
    if len(packet) != size:
        raise PacketError(RejectReason.LENGTH, f"{what}: {len(packet)} bytes, expected {size}")
    if verify_crc:
        (received,) = _U32.unpack_from(packet, crc_offset)
        computed = crc32_core(memoryview(packet)[: 4 * crc_words])
        if received != computed:
            raise PacketError(
                RejectReason.CRC, f"{what}: crc 0x{received:08x}, computed 0x{computed:08x}"
            )
    header: tuple[int, int, int, int, int] = _HEADER_STRUCT.unpack_from(packet, 0)
    if header[0] != LOWLEVEL:
        raise PacketError(
            RejectReason.LEVEL_FLAG, f"{what}: level flag 0x{header[0]:02x}, expected 0xff"
        )
    return header


def decode_low_cmd(packet: Packet, *, verify_crc: bool = True) -> LowCmd:
    """A low-level command from its 730-byte packet (the robot's side, for an emulator).

    Args:
        packet: the received bytes.
        verify_crc: check the CRC (turn off only to study a robot's packets).

    Raises:
        PacketError: wrong length, CRC or level flag (``reason`` says which).
    """
    header = _check(
        packet, LOW_CMD.size, LOW_CMD_CRC_WORDS, LOW_CMD_CRC_OFFSET, "LowCmd", verify_crc
    )
    floats = _view(packet, "<f4", _CMD_MOTOR_FLOATS, (N_MOTORS, 5), MOTOR_CMD.size)
    q, dq, tau, kp, kd = np.ascontiguousarray(floats.T, np.float64)
    level_flag, comm_version, robot_id, sn, band_width = header
    return LowCmd(
        mode=_view(packet, "u1", _CMD_MOTOR_MODE, (N_MOTORS,), MOTOR_CMD.size).copy(),
        q=q,
        dq=dq,
        tau=tau,
        kp=kp,
        kd=kd,
        led=_view(packet, "u1", _CMD_LED, (12,), 1).reshape(4, 3).copy(),
        wireless_remote=bytes(packet[_CMD_REMOTE : _CMD_REMOTE + 40]),
        level_flag=level_flag,
        comm_version=comm_version,
        robot_id=robot_id,
        sn=sn,
        band_width=band_width,
        reserve=_U32.unpack_from(packet, _CMD_RESERVE)[0],
    )


def decode_low_state(packet: Packet, *, verify_crc: bool = True) -> LowState:
    """A low-level state from its 891-byte packet, as the robot sends it.

    Args:
        packet: the received bytes.
        verify_crc: check the CRC (turn off only to study a robot's packets).

    Raises:
        PacketError: wrong length, CRC or level flag (``reason`` says which).
    """
    header = _check(
        packet, LOW_STATE.size, LOW_STATE_CRC_WORDS, LOW_STATE_CRC_OFFSET, "LowState", verify_crc
    )
    imu = _view(packet, "<f4", _STATE_IMU_FLOATS, (13,), 4).astype(np.float64)
    quaternion, gyroscope, accelerometer, rpy = (imu[part] for part in _IMU_SLICES)
    floats = _view(packet, "<f4", _STATE_MOTOR_FLOATS, (N_MOTORS, 7), MOTOR_STATE.size)
    q, dq, ddq, tau_est, q_raw, dq_raw, ddq_raw = np.ascontiguousarray(floats.T, np.float64)
    forces = _view(packet, "<i2", _STATE_FOOT_FORCE, (8,), 2).copy()
    level_flag, comm_version, robot_id, sn, band_width = header
    return LowState(
        imu_quaternion=quaternion,
        imu_gyroscope=gyroscope,
        imu_accelerometer=accelerometer,
        imu_rpy=rpy,
        imu_temperature=struct.unpack_from("<b", packet, _STATE_IMU_TEMPERATURE)[0],
        motor_mode=_view(packet, "u1", _STATE_MOTOR_MODE, (N_MOTORS,), MOTOR_STATE.size).copy(),
        q=q,
        dq=dq,
        ddq=ddq,
        tau_est=tau_est,
        q_raw=q_raw,
        dq_raw=dq_raw,
        ddq_raw=ddq_raw,
        motor_temperature=_view(
            packet, "i1", _STATE_MOTOR_TEMPERATURE, (N_MOTORS,), MOTOR_STATE.size
        ).copy(),
        foot_force=forces[:4],
        foot_force_est=forces[4:],
        tick=_U32.unpack_from(packet, _STATE_TICK)[0],
        wireless_remote=bytes(packet[_STATE_REMOTE : _STATE_REMOTE + 40]),
        level_flag=level_flag,
        comm_version=comm_version,
        robot_id=robot_id,
        sn=sn,
        band_width=band_width,
        reserve=_U32.unpack_from(packet, _STATE_RESERVE)[0],
    )


class PacketRejects:
    """Counts the received packets rejected, by reason, and decodes without raising.

    Attributes:
        counts: rejects so far by reason (every reason present, from 0).
        last_reason: the message of the last reject, or ``None``.
    """

    __slots__ = ("counts", "last_reason")

    def __init__(self) -> None:
        self.counts: dict[RejectReason, int] = dict.fromkeys(RejectReason, 0)
        self.last_reason: str | None = None

    @property
    def total(self) -> int:
        """Rejects so far, all reasons."""
        return sum(self.counts.values())

    def record(self, error: PacketError) -> None:
        """Count one reject."""
        self.counts[error.reason] += 1
        self.last_reason = str(error)

    def decode_low_state(self, packet: Packet, *, verify_crc: bool = True) -> LowState | None:
        """:func:`decode_low_state`, or ``None`` (counted) if the packet is rejected."""
        try:
            return decode_low_state(packet, verify_crc=verify_crc)
        except PacketError as error:
            self.record(error)
            return None

    def decode_low_cmd(self, packet: Packet, *, verify_crc: bool = True) -> LowCmd | None:
        """:func:`decode_low_cmd`, or ``None`` (counted) if the packet is rejected."""
        try:
            return decode_low_cmd(packet, verify_crc=verify_crc)
        except PacketError as error:
            self.record(error)
            return None
