"""The arm's Unitree A1 actuators over RS-485: frames laid out as motor_msg_A1B1.h says
(checked at the header's offsets, written here field by field), the gear and gain units,
the joints' travel, sense and zero, and a bus that goes stale or names a bad reply."""

import math
import struct
import sys

import numpy as np
import pytest

from player.backends.a1_codec import crc32_core
from player.backends.unitree_motor_bus import (
    GEAR_RATIO,
    KD_MAGIC,
    KP_MAGIC,
    LEAD,
    MODE_FOC,
    JointDrive,
    UnitreeArmBus,
    decode_state,
    default_drives,
    encode_command,
)
from player.exceptions import BackendError

R = GEAR_RATIO


def command_fields(frame: bytes) -> dict:
    """The command frame read at the header's offsets."""
    assert len(frame) == 34
    return {
        "head": frame[0:2], "id": frame[2], "mode": frame[4], "modify": frame[5],
        "T": struct.unpack_from("<h", frame, 12)[0], "W": struct.unpack_from("<h", frame, 14)[0],
        "Pos": struct.unpack_from("<i", frame, 16)[0],
        "K_P": struct.unpack_from("<h", frame, 20)[0],
        "K_W": struct.unpack_from("<h", frame, 22)[0],
        "crc": struct.unpack_from("<I", frame, 30)[0],
    }  # fmt: skip


def state_frame(motor_id: int, q_rotor: float, dq_rotor: float, tau_rotor: float,
                error: int = 0) -> bytes:  # fmt: skip
    """A motor's state frame written at the header's offsets, its CRC over 18 words."""
    frame = bytearray(78)
    frame[0:2], frame[2] = b"\xfe\xee", motor_id
    frame[4], frame[6], frame[7] = MODE_FOC, 35, error  # mode, temperature, error flags
    struct.pack_into("<h", frame, 12, round(tau_rotor * 256))
    struct.pack_into("<h", frame, 14, round(dq_rotor * 128))
    struct.pack_into("<i", frame, 30, round(q_rotor * 16384 / (2 * math.pi)))
    struct.pack_into("<I", frame, 74, crc32_core(bytes(frame[:72])))
    return bytes(frame)


def test_a_command_is_the_rotors_in_the_headers_fixed_point():
    frame = encode_command(3, MODE_FOC, q=0.5, dq=-2.0, kp=40.0, kd=1.5, tau=6.0)
    f = command_fields(frame)
    assert f["head"] == b"\xfe\xee" and f["id"] == 3 and f["mode"] == 10 and f["modify"] == 0xFF
    assert f["Pos"] == round(0.5 * R * 16384 / (2 * math.pi))
    assert f["W"] == round(-2.0 * R * 128)
    assert f["T"] == round(6.0 / R * 256)
    assert f["K_P"] == round(40.0 / R**2 / KP_MAGIC * 2048)
    assert f["K_W"] == round(1.5 / R**2 * KD_MAGIC * 1024)
    assert f["crc"] == crc32_core(frame[:28])
    # out of range saturates instead of wrapping
    assert command_fields(encode_command(0, MODE_FOC, 0, 0, 0, 0, tau=1e6))["T"] == 32767


def test_a_state_becomes_the_output_side_and_a_bad_one_is_named():
    state = decode_state(state_frame(2, q_rotor=R * 0.25, dq_rotor=R * 1.5, tau_rotor=2.0))
    assert state.motor_id == 2 and state.mode == MODE_FOC and state.temperature == 35
    assert state.q == pytest.approx(0.25, abs=1e-3) and state.dq == pytest.approx(1.5, abs=0.01)
    assert state.tau == pytest.approx(2.0 * R, abs=0.05)
    good = state_frame(2, 0.0, 0.0, 0.0)
    with pytest.raises(BackendError, match="a state of 77 bytes"):
        decode_state(good[:77])
    with pytest.raises(BackendError, match="bad CRC"):
        decode_state(good[:10] + bytes([good[10] ^ 1]) + good[11:])
    with pytest.raises(BackendError, match="head is 0000"):
        decode_state(bytes(2) + good[2:])


class Motors:
    """A stand-in serial port with motors behind it: each command is answered by its
    motor with the rotor state it holds."""

    def __init__(self, rotor_q: dict[int, float], silent: bool = False):
        self.rotor_q, self.silent = rotor_q, silent
        self.written: list[dict] = []
        self._reply = b""
        self.closed = False

    def write(self, frame: bytes) -> None:
        f = command_fields(frame)
        self.written.append(f)
        if not self.silent:
            self._reply = state_frame(f["id"], self.rotor_q[f["id"]], 0.0, 1.0)

    def read(self, size: int) -> bytes:
        reply, self._reply = self._reply[:size], b""
        return reply

    def close(self) -> None:
        self.closed = True


def test_the_bus_maps_joints_through_travel_sense_and_zero_on_two_ports():
    ports = {"/dev/A": Motors({0: R * 0.3, 1: R * -0.2}), "/dev/B": Motors({0: R * 2.0, 1: 0.0})}
    drives = list(default_drives("/dev/A", "/dev/B"))
    drives[1] = JointDrive(1, "/dev/A", direction=-1.0, zero=0.1)  # pitch: reversed, offset
    bus = UnitreeArmBus(drives, open_port=ports.__getitem__)
    bus.send(q=np.array([0.3, 0.0, 0.01, 0.0]), dq=np.zeros(4), kp=np.array([40, 40, 2000, 40.0]),
             kd=np.ones(4), tau=np.array([0.0, 0.0, 50.0, 0.0]))  # fmt: skip
    reading = bus.read()
    assert reading is not None and reading.sequence == 1
    # yaw: output 0.3 rad; pitch: -(-0.2 - 0.1) = 0.3 rad; extension: 2 rad of screw
    np.testing.assert_allclose(reading.q, [0.3, 0.3, 2.0 * LEAD / (2 * math.pi), 0.0], atol=1e-3)
    k = LEAD / (2 * math.pi)
    extension = ports["/dev/B"].written[0]
    assert extension["Pos"] == round(0.01 / k * R * 16384 / (2 * math.pi))  # 0.01 m of screw
    assert extension["T"] == round(50.0 * k / R * 256)  # 50 N on the screw
    assert extension["K_P"] == round(2000 * k * k / R**2 / KP_MAGIC * 2048)
    assert ports["/dev/A"].written[1]["Pos"] == round(0.1 * R * 16384 / (2 * math.pi))  # zero
    assert reading.tau[2] == pytest.approx(1.0 * R / k, rel=0.01)  # rotor torque -> force
    bus.close()
    assert all(port.closed for port in ports.values())


def test_a_silent_motor_leaves_the_last_reading_and_is_counted_a_wrong_one_is_named():
    ports = {"/dev/A": Motors({0: 0.0, 1: 0.0}), "/dev/B": Motors({0: 0.0, 1: 0.0})}
    bus = UnitreeArmBus(default_drives("/dev/A", "/dev/B"), open_port=ports.__getitem__)
    bus.request()
    first = bus.read()
    assert first is not None and all(f["mode"] == 0 for f in ports["/dev/A"].written)
    ports["/dev/B"].silent = True
    sent = len(ports["/dev/B"].written)
    bus.request()
    assert bus.read() is first and bus.missed_replies == 2  # both motors of that bus
    assert len(ports["/dev/B"].written) == sent + 2  # each still got its command
    ports["/dev/B"].silent = False
    ports["/dev/B"].rotor_q = {7: 0.0, 1: 0.0}

    def wrong_id(frame: bytes) -> None:  # motor 7 answers motor 0's command
        ports["/dev/B"].written.append(command_fields(frame))
        ports["/dev/B"]._reply = state_frame(7, 0.0, 0.0, 0.0)

    ports["/dev/B"].write = wrong_id
    with pytest.raises(BackendError, match="the reply came from motor 7"):
        bus.request()


def test_bad_setups_are_named(monkeypatch):
    with pytest.raises(BackendError, match="needs 4 joint drives, got 3"):
        UnitreeArmBus(default_drives("/dev/A", "/dev/B")[:3], open_port=lambda name: None)
    monkeypatch.setitem(sys.modules, "serial", None)  # import serial -> ImportError
    with pytest.raises(BackendError, match=r"cannot open /dev/A: .*pip install pyserial"):
        UnitreeArmBus(default_drives("/dev/A", "/dev/B"))
