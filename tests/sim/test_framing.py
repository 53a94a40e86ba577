"""The simulator's own framing and engines against the reference's golden packets (§1.2, §2.1,
§3.1): CRC vectors, stuffing, checksums, and whole request -> reply exchanges."""

from __future__ import annotations

import random

import pytest

from servokin import servos as tables
from servokin.sim import SimBus, SimServo
from servokin.sim.framing import (crc16, crc16_bitwise, extract_p1, extract_p2, p1_checksum,
                                  p1_packet, p2_packet, stuff, unstuff)


def h(text: str) -> bytes:
    return bytes.fromhex(text)


P2_VECTORS = [
    ("FF FF FD 00 01 03 00 01", "19 4E"),
    ("FF FF FD 00 01 07 00 55 00 06 04 26", "65 5D"),
    ("FF FF FD 00 FE 03 00 01", "31 42"),
    ("FF FF FD 00 01 07 00 02 84 00 04 00", "1D 15"),
    ("FF FF FD 00 01 08 00 55 00 A6 00 00 00", "8C C0"),
    ("FF FF FD 00 01 04 00 55 00", "A1 0C"),
    ("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02", "CE FA"),
]


@pytest.mark.parametrize("packet, crc", P2_VECTORS)
def test_crc16_reference_vectors(packet, crc):
    value = crc16(h(packet))
    assert bytes((value & 0xFF, value >> 8)) == h(crc)


def test_crc16_check_value_and_bitwise_equivalence():
    assert crc16(b"123456789") == 0xFEE8
    rng = random.Random(1)
    for _ in range(200):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
        assert crc16(data) == crc16_bitwise(data)


def test_crc16_agrees_with_the_sdk_table():
    from dynamixel_sdk.protocol2_packet_handler import Protocol2PacketHandler

    sdk = Protocol2PacketHandler()
    rng = random.Random(2)
    for _ in range(100):
        data = list(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
        assert crc16(bytes(data)) == sdk.updateCRC(0, data, len(data))


def test_stuffing_rule():
    assert stuff(h("55 00 FF FF FD 00")) == h("55 00 FF FF FD FD 00")
    assert unstuff(h("55 00 FF FF FD FD 00")) == h("55 00 FF FF FD 00")
    assert stuff(h("01 02 03")) == h("01 02 03")
    rng = random.Random(3)
    for _ in range(300):
        body = bytes(rng.choice((0xFF, 0xFD, 0x00)) for _ in range(rng.randrange(1, 20)))
        assert unstuff(stuff(body)) == body


def test_p2_packet_builder_matches_vectors():
    assert p2_packet(1, h("01")) == h("FF FF FD 00 01 03 00 01 19 4E")
    assert p2_packet(1, h("55 00")) == h("FF FF FD 00 01 04 00 55 00 A1 0C")


def test_p1_vectors():
    assert p1_packet(1, 0x01) == h("FF FF 01 02 01 FB")
    assert p1_packet(1, 0x00) == h("FF FF 01 02 00 FC")
    assert p1_packet(1, 0x02, h("2B 01")) == h("FF FF 01 04 02 2B 01 CC")
    assert p1_packet(1, 0x00, h("20")) == h("FF FF 01 03 00 20 DB")
    assert p1_checksum(h("01 05 03 0C 64 AA")) == 0xDC
    assert p1_checksum(h("FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03")) == 0x67
    assert p1_checksum(h("FE 09 92 00 02 01 1E 02 02 24")) == 0x1D
    assert p1_packet(1, 0x00, h("18 05")) == h("FF FF 01 04 00 18 05 DD")
    assert p1_checksum(h("01 0A 00 00 08 00 00 00 00 79 1E")) == 0x55


def test_extract_frames_by_length_and_resyncs():
    buffer = bytearray(h("00 13 FF") + h("FF FF FD 00 01 03 00 01 19 4E") + h("FF FF FD 00 01"))
    packets = extract_p2(buffer)
    assert [(p.servo_id, p.instruction, p.intact) for p in packets] == [(1, 1, True)]
    assert buffer == h("FF FF FD 00 01")          # the incomplete tail waits
    bad = bytearray(h("FF FF FD 00 01 03 00 01 19 4F"))
    assert not extract_p2(bad)[0].intact
    p1 = bytearray(h("FF FF FF 01 02 01 FB"))
    assert [(p.servo_id, p.instruction) for p in extract_p1(p1)] == [(1, 1)]


# -- whole exchanges: golden request in, golden reply out -------------------------------------

def exchange(bus: SimBus, request: str) -> bytes:
    return b"".join(chunk for _, chunk in bus.transact(h(request)))


def test_p2_ping_reply_golden():
    spec = tables.variant(tables.XL430_W250, model_number=1030, firmware=38)
    bus = SimBus("dxl2", [SimServo(spec, 1, baud=1_000_000)])
    assert exchange(bus, "FF FF FD 00 01 03 00 01 19 4E") == \
        h("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")


def test_p2_read_reply_golden():
    servo = SimServo(tables.XL430_W250, baud=1_000_000, servo_id=1, position=166)
    bus = SimBus("dxl2", [servo])
    assert exchange(bus, "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15") == \
        h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")


def test_p2_write_ok_status_golden():
    bus = SimBus("dxl2", [SimServo(tables.XL430_W250, baud=1_000_000, servo_id=1)])
    # write LED (65) = 1
    request = p2_packet(1, h("03 41 00 01"))
    assert b"".join(c for _, c in bus.transact(request)) == h("FF FF FD 00 01 04 00 55 00 A1 0C")
    assert bus.servo(1).read("LED") == 1


def test_p2_sync_read_golden_request_answers_in_listed_order():
    bus = SimBus("dxl2", [SimServo(tables.XL430_W250, 2, baud=1_000_000, position=200),
                          SimServo(tables.XL430_W250, 1, baud=1_000_000, position=100)])
    chunks = [c for _, c in bus.transact(h("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"))]
    assert [c[4] for c in chunks] == [1, 2]
    assert chunks[0] == p2_packet(1, h("55 00 64 00 00 00"))
    assert chunks[1] == p2_packet(2, h("55 00 C8 00 00 00"))


def test_p2_broadcast_ping_golden_request():
    bus = SimBus("dxl2", [SimServo(tables.XL430_W250, baud=1_000_000, servo_id=i)
                          for i in (3, 1, 2)])
    chunks = [c for _, c in bus.transact(h("FF FF FD 00 FE 03 00 01 31 42"))]
    assert [c[4] for c in chunks] == [1, 2, 3]
    assert all(len(c) == 14 for c in chunks)


def test_p2_status_is_stuffed():
    servo = SimServo(tables.XL430_W250, baud=1_000_000, servo_id=1)
    servo.poke("Profile_Velocity", 0x00FDFFFF)
    bus = SimBus("dxl2", [servo])
    reply = exchange(bus, p2_packet(1, h("02 70 00 04 00")).hex())
    assert reply[7:-2] == h("55 00 FF FF FD FD 00")
    assert reply[5] == 9                   # LEN counts the stuffed bytes: 55 00 + 5 + CRC


def test_p1_ping_and_read_golden():
    servo = SimServo(tables.AX_12A, 1, temperature=32)
    bus = SimBus("dxl1", [servo])
    assert exchange(bus, "FF FF 01 02 01 FB") == h("FF FF 01 02 00 FC")
    assert exchange(bus, "FF FF 01 04 02 2B 01 CC") == h("FF FF 01 03 00 20 DB")


def test_p1_sync_write_golden():
    bus = SimBus("dxl1", [SimServo(tables.AX_12A, 0), SimServo(tables.AX_12A, 1)])
    assert exchange(bus, "FF FF FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03 67") == b""
    assert bus.servo(0).read("Goal_Position") == 0x010
    assert bus.servo(0).read("Moving_Speed") == 0x150
    assert bus.servo(1).read("Goal_Position") == 0x220
    assert bus.servo(1).read("Moving_Speed") == 0x360


def test_p1_bulk_read_is_ignored_by_an_ax():
    bus = SimBus("dxl1", [SimServo(tables.AX_12A, 1), SimServo(tables.AX_12A, 2)])
    assert exchange(bus, "FF FF FE 09 92 00 02 01 1E 02 02 24 1D") == b""


def test_feetech_golden_exchanges():
    servos = [SimServo(tables.STS3215, 1, position=1304), SimServo(tables.STS3215, 2)]
    bus = SimBus("feetech", servos)
    assert exchange(bus, "FF FF 01 02 01 FB") == h("FF FF 01 02 00 FC")
    assert exchange(bus, "FF FF 01 04 02 38 02 BE") == h("FF FF 01 04 00 18 05 DD")
    assert exchange(bus, "FF FF 01 09 03 2A 00 08 00 00 E8 03 D5") == h("FF FF 01 02 00 FC")
    assert servos[0].read("Goal_Position") == 2048
    assert servos[0].read("Goal_Speed") == 1000


def test_feetech_sync_read_status_golden():
    servos = [SimServo(tables.STS3215, i, voltage=12.1, temperature=30) for i in (1, 2)]
    bus = SimBus("feetech", servos)
    chunks = [c for _, c in bus.transact(h("FF FF FE 06 82 38 08 01 02 36"))]
    assert chunks[0] == h("FF FF 01 0A 00 00 08 00 00 00 00 79 1E 55")
    assert chunks[1][2] == 2 and len(chunks) == 2


def test_bad_crc_gets_crc_error_and_bad_checksum_gets_flag_or_silence():
    bus = SimBus("dxl2", [SimServo(tables.XL430_W250, baud=1_000_000, servo_id=1)])
    reply = exchange(bus, "FF FF FD 00 01 03 00 01 19 4F")
    assert reply[8] == 0x03
    ax = SimBus("dxl1", [SimServo(tables.AX_12A, 1)])
    assert exchange(ax, "FF FF 01 02 01 FA")[4] & 0x10
    sts = SimBus("feetech", [SimServo(tables.STS3215, 1)])
    assert exchange(sts, "FF FF 01 02 01 FA") == b""
