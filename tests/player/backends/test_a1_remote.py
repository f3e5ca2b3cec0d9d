"""The A1 remote's 40 bytes: the button bits of unitree_joystick.h, the sticks, the stop."""

import struct

import pytest

from player.backends.a1_remote import (
    BUTTONS,
    EMERGENCY_STOP_BUTTONS,
    REMOTE_SIZE,
    RemoteReading,
    button_mask,
    buttons_held,
    decode_remote,
    encode_remote,
)


def raw_remote(buttons: int, lx=0.0, rx=0.0, ry=0.0, l2=0.0, ly=0.0) -> bytes:
    """The struct as the SDK lays it out, written field by field (not through the module)."""
    head = bytes([0xFE, 0xEF])
    sticks = b"".join(struct.pack("<f", x) for x in (lx, rx, ry, l2, ly))
    return head + buttons.to_bytes(2, "little") + sticks + bytes(16)


def test_the_button_bits_follow_the_declaration_order_from_the_least_significant_bit():
    assert len(BUTTONS) == 16
    assert button_mask(["R1"]) == 0x0001
    assert button_mask(["L2"]) == 0x0020
    assert button_mask(["A"]) == 0x0100
    assert button_mask(["B"]) == 0x0200
    assert button_mask(["left"]) == 0x8000
    assert button_mask(EMERGENCY_STOP_BUTTONS) == 0x0220


def test_decode_reads_the_buttons_and_sticks_and_encode_round_trips():
    raw = raw_remote(0x0220 | 0x0001, lx=0.5, rx=-0.25, ry=1.0, l2=0.75, ly=-1.0)
    assert len(raw) == REMOTE_SIZE
    reading = decode_remote(raw)
    assert reading == RemoteReading(0x0221, 0.5, -0.25, 1.0, 0.75, -1.0)
    assert reading.held(["L2", "B"]) and reading.held(["R1"]) and not reading.held(["A"])
    assert decode_remote(encode_remote(reading)) == reading


def test_the_stop_needs_every_button_of_the_combination():
    mask = button_mask(EMERGENCY_STOP_BUTTONS)
    assert buttons_held(raw_remote(0x0220), mask)
    assert buttons_held(raw_remote(0xFFFF), mask)
    assert not buttons_held(raw_remote(0x0020), mask)  # L2 alone
    assert not buttons_held(raw_remote(0x0200), mask)  # B alone
    assert not buttons_held(bytes(REMOTE_SIZE), mask)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="unknown remote button 'C'"):
        button_mask(["L2", "C"])
    with pytest.raises(ValueError, match="must be 40 bytes, got 39"):
        decode_remote(bytes(39))
