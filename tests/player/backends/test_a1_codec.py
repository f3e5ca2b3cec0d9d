"""The A1 low-level packet codec: layout, CRC, round trips, rejection and counting."""

import struct
import timeit
from pathlib import Path

import numpy as np
import pytest

from models import RobotModel
from models.robot_description import LEG_NAMES
from player.backends import a1_codec as codec
from player.backends.a1_codec import (
    LOW_CMD,
    LOW_CMD_DTYPE,
    LOW_STATE,
    LOW_STATE_DTYPE,
    LOWLEVEL,
    MODEL_LEG_JOINT_NAMES,
    MODEL_LEG_TO_SDK_MOTOR,
    SDK_MOTOR_NAMES,
    LowCmd,
    LowState,
    PacketError,
    PacketRejects,
    RejectReason,
    crc32_core,
    decode_low_cmd,
    decode_low_state,
    encode_low_cmd,
    encode_low_state,
)
from player.exceptions import BackendError

# The CRC of the 730-byte LowCmd that is all zero but levelFlag = 0xff, over its first 181
# words (724 bytes). Computed once with _crc32_core_reference below (the SDK's C loop,
# transcribed bit by bit) and written here so that a change to either implementation shows.
ZERO_LOW_CMD_CRC = 0xB0253D4C
# The same for the 891-byte LowState: all zero but levelFlag = 0xff, 221 words (884 bytes).
ZERO_LOW_STATE_CRC = 0xBE954E4B


def _crc32_core_reference(words: list[int]) -> int:
    """``crc32_core(uint32_t *ptr, uint32_t len)`` as the Unitree examples write it in C."""
    crc = 0xFFFFFFFF
    polynomial = 0x04C11DB7
    for data in words:
        xbit = 1 << 31
        for _ in range(32):
            carry = crc & 0x80000000  # if (CRC32 & 0x80000000) { CRC32 <<= 1; CRC32 ^= poly; }
            crc = (crc << 1) & 0xFFFFFFFF
            if carry:
                crc ^= polynomial
            if data & xbit:
                crc ^= polynomial
            xbit >>= 1
    return crc


def _crc_of_words(data: bytes) -> int:
    return _crc32_core_reference(list(struct.unpack(f"<{len(data) // 4}I", data)))


def _float32(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, np.float32).astype(np.float64)


def _random_cmd(rng: np.random.Generator) -> LowCmd:
    return LowCmd(
        mode=rng.integers(0, 256, codec.N_MOTORS).astype(np.uint8),
        q=rng.normal(0.0, 2.0, codec.N_MOTORS),
        dq=rng.normal(0.0, 20.0, codec.N_MOTORS),
        tau=rng.normal(0.0, 30.0, codec.N_MOTORS),
        kp=rng.uniform(0.0, 300.0, codec.N_MOTORS),
        kd=rng.uniform(0.0, 10.0, codec.N_MOTORS),
        led=rng.integers(0, 256, (4, 3)).astype(np.uint8),
        wireless_remote=rng.bytes(40),
        comm_version=int(rng.integers(0, 2**16)),
        robot_id=int(rng.integers(0, 2**16)),
        sn=int(rng.integers(0, 2**32)),
        band_width=int(rng.integers(0, 256)),
        reserve=int(rng.integers(0, 2**32)),
    )


def _random_state(rng: np.random.Generator) -> LowState:
    quaternion = rng.normal(size=4)
    return LowState(
        imu_quaternion=quaternion / np.linalg.norm(quaternion),
        imu_gyroscope=rng.normal(0.0, 3.0, 3),
        imu_accelerometer=rng.normal(0.0, 10.0, 3),
        imu_rpy=rng.uniform(-np.pi, np.pi, 3),
        imu_temperature=int(rng.integers(-128, 128)),
        motor_mode=rng.integers(0, 256, codec.N_MOTORS).astype(np.uint8),
        q=rng.normal(0.0, 2.0, codec.N_MOTORS),
        dq=rng.normal(0.0, 20.0, codec.N_MOTORS),
        ddq=rng.normal(0.0, 200.0, codec.N_MOTORS),
        tau_est=rng.normal(0.0, 30.0, codec.N_MOTORS),
        q_raw=rng.normal(0.0, 2.0, codec.N_MOTORS),
        dq_raw=rng.normal(0.0, 20.0, codec.N_MOTORS),
        ddq_raw=rng.normal(0.0, 200.0, codec.N_MOTORS),
        motor_temperature=rng.integers(-128, 128, codec.N_MOTORS).astype(np.int8),
        foot_force=rng.integers(-(2**15), 2**15, 4).astype(np.int16),
        foot_force_est=rng.integers(-(2**15), 2**15, 4).astype(np.int16),
        tick=int(rng.integers(0, 2**32)),
        wireless_remote=rng.bytes(40),
        comm_version=int(rng.integers(0, 2**16)),
        robot_id=int(rng.integers(0, 2**16)),
        sn=int(rng.integers(0, 2**32)),
        band_width=int(rng.integers(0, 256)),
        reserve=int(rng.integers(0, 2**32)),
    )


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


# ------------------------------------------------------------------------------ layout
def test_struct_sizes_are_the_headers():
    assert codec.MOTOR_CMD.size == 33
    assert codec.MOTOR_STATE.size == 38
    assert codec.IMU.size == 53
    assert codec.LED.size == 3
    assert LOW_CMD.size == LOW_CMD_DTYPE.itemsize == 730
    assert LOW_STATE.size == LOW_STATE_DTYPE.itemsize == 891
    assert struct.calcsize("<BHHIB") == 10  # levelFlag, commVersion, robotID, SN, bandWidth


def test_field_offsets():
    cmd = {name: LOW_CMD_DTYPE.fields[name][1] for name in LOW_CMD_DTYPE.names}
    assert cmd == {
        "levelFlag": 0,
        "commVersion": 1,
        "robotID": 3,
        "SN": 5,
        "bandWidth": 9,
        "motorCmd": 10,
        "led": 670,
        "wirelessRemote": 682,
        "reserve": 722,
        "crc": 726,
    }
    state = {name: LOW_STATE_DTYPE.fields[name][1] for name in LOW_STATE_DTYPE.names}
    assert state == {
        "levelFlag": 0,
        "commVersion": 1,
        "robotID": 3,
        "SN": 5,
        "bandWidth": 9,
        "imu": 10,
        "motorState": 63,
        "footForce": 823,
        "footForceEst": 831,
        "tick": 839,
        "wirelessRemote": 843,
        "reserve": 883,
        "crc": 887,
    }
    assert codec.LOW_CMD_CRC_OFFSET == 726 and codec.LOW_STATE_CRC_OFFSET == 887
    assert codec.LOW_CMD_CRC_WORDS == 181 and codec.LOW_STATE_CRC_WORDS == 221


def test_encoded_command_bytes_sit_at_the_header_offsets():
    cmd = _random_cmd(np.random.default_rng(1))
    packet = encode_low_cmd(cmd)
    assert struct.unpack_from("<BHHIB", packet, 0) == (
        LOWLEVEL,
        cmd.comm_version,
        cmd.robot_id,
        cmd.sn,
        cmd.band_width,
    )
    for k in (0, 3, 11, 19):  # MotorCmd k at 10 + 33 k: mode, q, dq, tau, Kp, Kd
        values = struct.unpack_from("<B5f", packet, 10 + 33 * k)
        assert values[0] == cmd.mode[k]
        expected = _float32(np.array([cmd.q[k], cmd.dq[k], cmd.tau[k], cmd.kp[k], cmd.kd[k]]))
        np.testing.assert_array_equal(values[1:], expected)
        assert packet[10 + 33 * k + 21 : 10 + 33 * k + 33] == bytes(12)  # reserve[3]
    assert packet[670:682] == cmd.led.tobytes()
    assert packet[682:722] == cmd.wireless_remote
    assert struct.unpack_from("<I", packet, 722)[0] == cmd.reserve
    assert struct.unpack_from("<I", packet, 726)[0] == _crc_of_words(packet[:724])
    # the struct format strings read the same packet the same way
    fields = LOW_CMD.unpack(packet)
    assert fields[:5] == struct.unpack_from("<BHHIB", packet, 0)
    assert fields[5 + 9 * 3] == cmd.mode[3] and fields[5 + 9 * 3 + 1] == np.float32(cmd.q[3])
    assert fields[-1] == struct.unpack_from("<I", packet, 726)[0]


def test_encoded_state_bytes_sit_at_the_header_offsets():
    state = _random_state(np.random.default_rng(2))
    packet = encode_low_state(state)
    np.testing.assert_array_equal(
        struct.unpack_from("<13f", packet, 10),
        _float32(
            np.concatenate(
                [state.imu_quaternion, state.imu_gyroscope, state.imu_accelerometer, state.imu_rpy]
            )
        ),
    )
    assert struct.unpack_from("<f", packet, 10)[0] == np.float32(state.imu_quaternion[0])  # w
    assert struct.unpack_from("<b", packet, 62)[0] == state.imu_temperature
    for k in (0, 5, 19):  # MotorState k at 63 + 38 k
        base = 63 + 38 * k
        mode, *floats, temperature = struct.unpack_from("<B7fb", packet, base)
        assert mode == state.motor_mode[k] and temperature == state.motor_temperature[k]
        expected = [state.q, state.dq, state.ddq, state.tau_est, state.q_raw, state.dq_raw]
        expected.append(state.ddq_raw)
        np.testing.assert_array_equal(floats, _float32(np.array([a[k] for a in expected])))
    np.testing.assert_array_equal(struct.unpack_from("<4h", packet, 823), state.foot_force)
    np.testing.assert_array_equal(struct.unpack_from("<4h", packet, 831), state.foot_force_est)
    assert struct.unpack_from("<I", packet, 839)[0] == state.tick
    assert packet[843:883] == state.wireless_remote
    assert struct.unpack_from("<I", packet, 883)[0] == state.reserve
    assert struct.unpack_from("<I", packet, 887)[0] == _crc_of_words(packet[:884])
    fields = LOW_STATE.unpack(packet)  # the struct format string reads the same bytes
    assert fields[5] == np.float32(state.imu_quaternion[0])
    assert fields[-43] == state.tick  # ..., tick, wirelessRemote (40 B), reserve, crc
    assert bytes(fields[-42:-2]) == state.wireless_remote
    assert fields[-2:] == (state.reserve, _crc_of_words(packet[:884]))


# --------------------------------------------------------------------------------- CRC
def test_crc_reference_reproduces_the_stm32_crc_unit():
    # The STM32 CRC peripheral (the same word-fed, MSB-first, no-XOR CRC-32) gives
    # 0xDF8A8A2B for the single word 0x12345678 from reset; the reference must agree.
    assert _crc32_core_reference([0x12345678]) == 0xDF8A8A2B
    assert crc32_core(struct.pack("<I", 0x12345678)) == 0xDF8A8A2B
    assert crc32_core(b"") == 0xFFFFFFFF  # the initial value, no final XOR


def test_crc_matches_the_bitwise_reference_on_random_words():
    rng = np.random.default_rng(3)
    for n_words in (1, 2, 7, 181, 221):
        data = rng.bytes(4 * n_words)
        assert crc32_core(data) == _crc_of_words(data)
        assert crc32_core(bytearray(data)) == crc32_core(memoryview(data)) == _crc_of_words(data)


def test_crc_hard_vectors_of_the_zero_packets():
    zero_cmd = bytearray(730)
    zero_cmd[0] = 0xFF
    assert _crc_of_words(bytes(zero_cmd[:724])) == ZERO_LOW_CMD_CRC
    assert crc32_core(bytes(zero_cmd[:724])) == ZERO_LOW_CMD_CRC
    packet = encode_low_cmd(LowCmd.zeros())
    assert packet == bytes(zero_cmd[:726]) + ZERO_LOW_CMD_CRC.to_bytes(4, "little")
    zero_state = bytearray(891)
    zero_state[0] = 0xFF
    assert crc32_core(bytes(zero_state[:884])) == ZERO_LOW_STATE_CRC
    assert _crc_of_words(bytes(zero_state[:884])) == ZERO_LOW_STATE_CRC


def test_crc_takes_whole_words_and_leaves_the_reserve_tail_out():
    with pytest.raises(ValueError, match="whole 32-bit words"):
        crc32_core(bytes(7))
    packet = bytearray(encode_low_cmd(LowCmd.zeros()))
    packet[724] ^= 0xFF  # bytes 724, 725 (end of reserve) are past the 181st word
    assert decode_low_cmd(bytes(packet)).reserve == 0xFF << 16
    state = bytearray(encode_low_state(LowState.zeros()))
    state[886] ^= 0x01  # bytes 884..886 are past the 221st word
    decode_low_state(bytes(state))


# ------------------------------------------------------------------------- round trips
def test_command_round_trip_to_float32():
    rng = np.random.default_rng(4)
    for _ in range(20):
        cmd = _random_cmd(rng)
        packet = encode_low_cmd(cmd)
        assert len(packet) == 730
        back = decode_low_cmd(packet)
        for name in ("q", "dq", "tau", "kp", "kd"):
            value = getattr(back, name)
            assert value.dtype == np.float64 and value.flags.c_contiguous
            np.testing.assert_array_equal(value, _float32(getattr(cmd, name)), err_msg=name)
        np.testing.assert_array_equal(back.mode, cmd.mode)
        np.testing.assert_array_equal(back.led, cmd.led)
        assert back.wireless_remote == cmd.wireless_remote
        assert (back.level_flag, back.comm_version, back.robot_id, back.sn) == (
            LOWLEVEL,
            cmd.comm_version,
            cmd.robot_id,
            cmd.sn,
        )
        assert (back.band_width, back.reserve) == (cmd.band_width, cmd.reserve)
        assert encode_low_cmd(back) == packet  # byte-exact the other way


def test_state_round_trip_to_float32():
    rng = np.random.default_rng(5)
    float_fields = (
        "imu_quaternion",
        "imu_gyroscope",
        "imu_accelerometer",
        "imu_rpy",
        "q",
        "dq",
        "ddq",
        "tau_est",
        "q_raw",
        "dq_raw",
        "ddq_raw",
    )
    exact_fields = ("motor_mode", "motor_temperature", "foot_force", "foot_force_est")
    scalar_fields = ("imu_temperature", "tick", "wireless_remote", "level_flag", "comm_version")
    scalar_fields += ("robot_id", "sn", "band_width", "reserve")
    for _ in range(20):
        state = _random_state(rng)
        packet = encode_low_state(state)
        assert len(packet) == 891
        back = decode_low_state(packet)
        for name in float_fields:
            value = getattr(back, name)
            assert value.dtype == np.float64 and value.flags.c_contiguous
            np.testing.assert_array_equal(value, _float32(getattr(state, name)), err_msg=name)
        for name in exact_fields:
            np.testing.assert_array_equal(getattr(back, name), getattr(state, name), name)
            assert getattr(back, name).dtype == getattr(state, name).dtype
        for name in scalar_fields:
            assert getattr(back, name) == getattr(state, name), name
        assert encode_low_state(back) == packet


def test_decoders_take_bytearray_and_memoryview():
    packet = encode_low_state(_random_state(np.random.default_rng(6)))
    expected = decode_low_state(packet)
    for view in (bytearray(packet), memoryview(packet)):
        np.testing.assert_array_equal(decode_low_state(view).q, expected.q)
    cmd_packet = encode_low_cmd(_random_cmd(np.random.default_rng(7)))
    assert decode_low_cmd(memoryview(cmd_packet)).sn == decode_low_cmd(cmd_packet).sn


def test_messages_check_their_shapes():
    cmd = LowCmd.zeros()
    with pytest.raises(ValueError, match=r"LowCmd.kp has shape \(12,\)"):
        LowCmd(cmd.mode, cmd.q, cmd.dq, cmd.tau, np.zeros(12), cmd.kd, cmd.led)
    with pytest.raises(ValueError, match="wireless_remote"):
        LowCmd(cmd.mode, cmd.q, cmd.dq, cmd.tau, cmd.kp, cmd.kd, cmd.led, bytes(39))
    state = LowState.zeros()
    with pytest.raises(ValueError, match=r"LowState.foot_force has shape \(3,\)"):
        LowState(**{**_fields(state), "foot_force": np.zeros(3, np.int16)})
    with pytest.raises(TypeError, match="LowState.q is a list, not a numpy array"):
        LowState(**{**_fields(state), "q": [0.0] * 20})
    np.testing.assert_array_equal(state.imu_quaternion, [1.0, 0.0, 0.0, 0.0])


# --------------------------------------------------------------------------- rejection
def test_wrong_length_is_rejected():
    packet = encode_low_cmd(LowCmd.zeros())
    for bad in (packet[:-1], packet + b"\x00", b"", encode_low_state(LowState.zeros())):
        with pytest.raises(PacketError, match="LowCmd: .* bytes, expected 730") as caught:
            decode_low_cmd(bad)
        assert caught.value.reason is RejectReason.LENGTH
    with pytest.raises(PacketError, match="expected 891") as caught:
        decode_low_state(packet)
    assert caught.value.reason == "length"
    assert isinstance(caught.value, BackendError)


def test_wrong_crc_is_rejected():
    packet = bytearray(encode_low_state(_random_state(np.random.default_rng(8))))
    for index in (0, 100, 883, 887, 890):  # payload bytes and the crc itself
        corrupt = bytearray(packet)
        corrupt[index] ^= 0x10
        with pytest.raises(PacketError, match="LowState: crc 0x") as caught:
            decode_low_state(bytes(corrupt))
        assert caught.value.reason is RejectReason.CRC
    cmd = bytearray(encode_low_cmd(LowCmd.zeros()))
    cmd[726] ^= 0x01
    with pytest.raises(PacketError, match="computed 0xb0253d4c") as caught:
        decode_low_cmd(bytes(cmd))
    assert caught.value.reason is RejectReason.CRC
    assert decode_low_cmd(bytes(cmd), verify_crc=False).level_flag == LOWLEVEL  # study mode


def test_wrong_level_flag_is_rejected():
    high = encode_low_cmd(LowCmd(**{**_fields(LowCmd.zeros()), "level_flag": codec.HIGHLEVEL}))
    with pytest.raises(PacketError, match="level flag 0x00, expected 0xff") as caught:
        decode_low_cmd(high)  # a good CRC, the wrong level
    assert caught.value.reason is RejectReason.LEVEL_FLAG
    state = encode_low_state(LowState(**{**_fields(LowState.zeros()), "level_flag": 0xF0}))
    with pytest.raises(PacketError, match="level flag 0xf0") as caught:
        decode_low_state(state)
    assert caught.value.reason is RejectReason.LEVEL_FLAG
    corrupt = bytearray(state)
    corrupt[0] = 0xFF  # the flag fixed by hand: now the CRC is wrong, and checked first
    with pytest.raises(PacketError) as caught:
        decode_low_state(bytes(corrupt))
    assert caught.value.reason is RejectReason.CRC


def _fields(message: LowCmd | LowState) -> dict:
    return {name: getattr(message, name) for name in type(message).__dataclass_fields__}


def test_rejects_are_counted_not_raised():
    rejects = PacketRejects()
    assert rejects.total == 0 and rejects.last_reason is None
    assert set(rejects.counts) == set(RejectReason)
    good = encode_low_state(_random_state(np.random.default_rng(9)))
    bad_crc = bytearray(good)
    bad_crc[200] ^= 0x01
    high = encode_low_state(LowState(**{**_fields(LowState.zeros()), "level_flag": 0x00}))
    assert isinstance(rejects.decode_low_state(good), LowState)
    assert rejects.decode_low_state(good[:100]) is None
    assert rejects.decode_low_state(bytes(bad_crc)) is None
    assert rejects.decode_low_state(bytes(bad_crc)) is None
    assert rejects.decode_low_state(high) is None
    assert rejects.counts == {
        RejectReason.LENGTH: 1,
        RejectReason.CRC: 2,
        RejectReason.LEVEL_FLAG: 1,
    }
    assert rejects.counts["crc"] == 2  # the reasons are strings too
    assert rejects.total == 4
    assert rejects.last_reason == "LowState: level flag 0x00, expected 0xff"
    assert isinstance(rejects.decode_low_cmd(encode_low_cmd(LowCmd.zeros())), LowCmd)
    assert rejects.decode_low_cmd(good) is None
    assert rejects.counts[RejectReason.LENGTH] == 2 and rejects.total == 5
    assert rejects.last_reason == "LowCmd: 891 bytes, expected 730"


# ------------------------------------------------------------------ motor slots, limits
def test_model_to_sdk_motor_map_is_a_permutation():
    assert sorted(MODEL_LEG_TO_SDK_MOTOR) == list(range(12))
    assert MODEL_LEG_TO_SDK_MOTOR[MODEL_LEG_JOINT_NAMES.index("FL_hip_joint")] == 3
    assert SDK_MOTOR_NAMES[3] == "FL_0" and codec.SDK_LEG_INDEX["FL"] == 1
    parts = ("hip", "thigh", "calf")
    for joint, slot in zip(MODEL_LEG_JOINT_NAMES, MODEL_LEG_TO_SDK_MOTOR, strict=True):
        leg, part, _ = joint.split("_")
        assert SDK_MOTOR_NAMES[slot] == f"{leg}_{parts.index(part)}"
        assert slot == 3 * codec.SDK_LEG_INDEX[leg] + parts.index(part)
    mapping = np.asarray(MODEL_LEG_TO_SDK_MOTOR)
    np.testing.assert_array_equal(mapping[mapping], np.arange(12))  # its own inverse
    q_model = np.arange(12.0)
    q_sdk = np.zeros(codec.N_MOTORS)
    q_sdk[list(MODEL_LEG_TO_SDK_MOTOR)] = q_model
    assert q_sdk[0] == q_model[3]  # FR_0 is the model's FR_hip
    np.testing.assert_array_equal(q_sdk[list(MODEL_LEG_TO_SDK_MOTOR)], q_model)


def test_model_leg_joints_are_the_robot_models(robot):
    assert LEG_NAMES == ("FL", "FR", "RL", "RR")
    assert robot.actuated_joint_names[:12] == MODEL_LEG_JOINT_NAMES


def test_vendor_joint_limits_round_the_urdfs(robot):
    lower = np.array([codec.A1_HIP_MIN, codec.A1_THIGH_MIN, codec.A1_CALF_MIN] * 4)
    upper = np.array([codec.A1_HIP_MAX, codec.A1_THIGH_MAX, codec.A1_CALF_MAX] * 4)
    index = [robot.joint_names.index(name) for name in MODEL_LEG_JOINT_NAMES]
    np.testing.assert_allclose(robot.q_lower[index], lower, atol=5e-3)
    np.testing.assert_allclose(robot.q_upper[index], upper, atol=5e-3)


def test_no_socket_in_the_codec():
    source = Path(codec.__file__).read_text(encoding="utf-8")
    assert "import socket" not in source and "from socket" not in source


# --------------------------------------------------------------------------- timing
def test_print_encode_decode_times():
    cmd = _random_cmd(np.random.default_rng(10))
    state = _random_state(np.random.default_rng(11))
    cmd_packet, state_packet = encode_low_cmd(cmd), encode_low_state(state)
    for name, call in (
        ("encode_low_cmd", lambda: encode_low_cmd(cmd)),
        ("decode_low_cmd", lambda: decode_low_cmd(cmd_packet)),
        ("encode_low_state", lambda: encode_low_state(state)),
        ("decode_low_state", lambda: decode_low_state(state_packet)),
        ("crc32_core(884 B)", lambda: crc32_core(state_packet[:884])),
    ):
        best = min(timeit.repeat(call, number=2000, repeat=5)) / 2000
        print(f"{name}: {best * 1e6:.1f} us")  # informative only: no assertion on time
