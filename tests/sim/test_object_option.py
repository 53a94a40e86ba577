"""sim://?object=ID:TICK: an object the servo's shaft cannot pass; driven against it, the
servo stops there and its load grows with how far its goal lies beyond it (through the
unmodified Feetech SDK)."""

from __future__ import annotations

import time

import pytest

from servokin.sim import OptionError
from servokin.sim.options import from_pairs

from .conftest import scs

TORQUE, GOAL, PRESENT, LOAD = 40, 42, 56, 60


def _sign_magnitude(raw: int, bit: int) -> int:
    magnitude = raw & ((1 << bit) - 1)
    return -magnitude if raw & (1 << bit) else magnitude


def test_a_servo_closing_on_an_object_stops_and_presses():
    port, packet = scs("sim://?protocol=feetech&ids=6&position=3000&object=6:2500")
    packet.write1ByteTxRx(port, 6, TORQUE, 1)
    packet.write2ByteTxRx(port, 6, GOAL, 2450)                 # 50 ticks into the object
    time.sleep(0.3)                                             # the STS3215 moves ~3000 ticks/s
    present, _, _ = packet.read2ByteTxRx(port, 6, PRESENT)
    shallow, _, _ = packet.read2ByteTxRx(port, 6, LOAD)
    packet.write2ByteTxRx(port, 6, GOAL, 2000)                 # much further in
    time.sleep(0.05)
    deep, _, _ = packet.read2ByteTxRx(port, 6, LOAD)
    assert present == 2500
    assert 0 < abs(_sign_magnitude(shallow, 10)) < abs(_sign_magnitude(deep, 10)) == 1000
    packet.write2ByteTxRx(port, 6, GOAL, 2800)                 # away from it: free to move
    time.sleep(0.3)
    present, _, _ = packet.read2ByteTxRx(port, 6, PRESENT)
    assert present == 2800
    port.closePort()


@pytest.mark.parametrize("text, message", [("2500", "ID:TICK"), ("9:2500", "no servo at id 9")])
def test_object_option_errors(text, message):
    with pytest.raises(OptionError, match=message):
        from_pairs({"protocol": "feetech", "ids": "6", "object": text})
