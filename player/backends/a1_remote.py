"""The A1's wireless remote, as ``LowState.wirelessRemote`` carries it: a pure decoder.

Source: ``include/unitree_legged_sdk/unitree_joystick.h`` of unitree_legged_sdk ``v3.3.1``
(commit ``20929b5``), ``xRockerBtnDataStruct``, 40 bytes, little-endian::

    0 head[2] u8, 2 btn u16 (a bit field), 4 lx, 8 rx, 12 ry, 16 L2, 20 ly (f32), 24 idle[16]

``btn`` is a union of 16 one-bit fields declared R1, L1, start, select, R2, L2, F1, F2, A,
B, X, Y, up, right, down, left; GCC and Clang allocate bit fields from the least
significant bit on little-endian targets, so R1 is bit 0 and left is bit 15. The SDK's
``example_wirelessHandle.cpp`` reads it with ``memcpy(&keyData, state.wirelessRemote, 40)``.

The emergency stop is a combination of buttons (:data:`EMERGENCY_STOP_BUTTONS`): L2 + B,
the combination Unitree's own low-level controller ``unitree_guide`` (``WirelessHandle``:
``L2_B``) uses for its passive state, in which every joint is damped.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass

REMOTE_SIZE = 40  # [bytes] sizeof(xRockerBtnDataStruct)
BUTTONS = (  # bit i of btn, unitree_joystick.h's declaration order
    "R1",
    "L1",
    "start",
    "select",
    "R2",
    "L2",
    "F1",
    "F2",
    "A",
    "B",
    "X",
    "Y",
    "up",
    "right",
    "down",
    "left",
)
BUTTON_BIT = {name: 1 << bit for bit, name in enumerate(BUTTONS)}
EMERGENCY_STOP_BUTTONS = ("L2", "B")  # held together: latch damping (unitree_guide's L2_B)
_LAYOUT = struct.Struct("<2BH5f16x")
assert _LAYOUT.size == REMOTE_SIZE


@dataclass(frozen=True, slots=True)
class RemoteReading:
    """One reading of the remote.

    Attributes:
        buttons: the ``btn`` bit field (bit i is :data:`BUTTONS` [i], 1 = held).
        lx, rx, ry, ly: [-1, 1] stick axes.
        l2: [0, 1] the analogue L2 trigger.
    """

    buttons: int
    lx: float
    rx: float
    ry: float
    l2: float
    ly: float

    def held(self, names: Iterable[str]) -> bool:
        """Whether every button in ``names`` is held."""
        return button_mask(names) & self.buttons == button_mask(names)


def button_mask(names: Iterable[str]) -> int:
    """The ``btn`` bits of the named buttons.

    Raises:
        ValueError: a name not in :data:`BUTTONS`.
    """
    mask = 0
    for name in names:
        if name not in BUTTON_BIT:
            raise ValueError(f"unknown remote button {name!r}: expected one of {BUTTONS}")
        mask |= BUTTON_BIT[name]
    return mask


def decode_remote(raw: bytes | bytearray | memoryview) -> RemoteReading:
    """The remote's reading from the 40 ``wirelessRemote`` bytes.

    Raises:
        ValueError: not 40 bytes.
    """
    if len(raw) != REMOTE_SIZE:
        raise ValueError(f"wirelessRemote must be {REMOTE_SIZE} bytes, got {len(raw)}")
    _, _, buttons, lx, rx, ry, l2, ly = _LAYOUT.unpack(raw)
    return RemoteReading(buttons, lx, rx, ry, l2, ly)


def encode_remote(reading: RemoteReading) -> bytes:
    """The 40 ``wirelessRemote`` bytes of ``reading`` (head and idle bytes zero): what an
    emulated remote sends."""
    return _LAYOUT.pack(
        0, 0, reading.buttons, reading.lx, reading.rx, reading.ry, reading.l2, reading.ly
    )


def buttons_held(raw: bytes | bytearray | memoryview, mask: int) -> bool:
    """Whether every button of ``mask`` is held in the raw ``wirelessRemote`` bytes: the
    per-tick check (no object made)."""
    return int.from_bytes(raw[2:4], "little") & mask == mask
