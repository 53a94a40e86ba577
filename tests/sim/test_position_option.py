"""The sim:// ``position`` option (added for the hardware set-up tests): where each servo sits
at power-on, and what two servos at one id then look like on the wire."""

from __future__ import annotations

import pytest
import serial

from servokin.sim import OptionError
from servokin.sim.protocol_sim import parse_url

from .conftest import dxl


def test_one_position_per_servo_in_the_order_of_ids():
    port = serial.serial_for_url("sim://?ids=1,1,2&position=1000,1100,3000")
    assert [(s.id, s.position) for s in port.sim_bus.servos] == [(1, 1000), (1, 1100), (2, 3000)]
    port.close()


def test_one_position_for_all_and_the_default_centre():
    port = serial.serial_for_url("sim://?ids=1,2&position=1234")
    assert [s.position for s in port.sim_bus.servos] == [1234, 1234]
    port.close()
    port = serial.serial_for_url("sim://?protocol=dxl1&ids=1")
    assert port.sim_bus.servo(1).position == 512            # AX-12A centre
    port.close()


@pytest.mark.parametrize("url, says", [
    ("sim://?ids=1,2,3&position=1,2", "one per id"),
    ("sim://?position=abc", "position: expected ticks"),
    ("sim://?position=5000", "outside XL430-W250's ticks 0..4095"),
    ("sim://?protocol=dxl1&position=1024", "outside AX-12A's ticks 0..1023"),
    ("sim://?position=nan", "outside"),
])
def test_bad_positions_are_refused_by_name(url, says):
    with pytest.raises(OptionError, match=says.replace("(", r"\(").replace(".", r"\.")):
        parse_url(url)


def test_two_servos_at_one_id_collide_on_a_position_read_only_when_positions_differ(
        short_timeouts):
    # identical replies pass intact (the bus ANDs them); different positions garble them
    for positions, intact in (("2048,2048", True), ("2048,2085", False)):
        port, packet = dxl(f"sim://?ids=1,1&position={positions}")
        _, result, _ = packet.read4ByteTxRx(port, 1, 132)     # Present_Position
        assert (result == 0) is intact, positions
        port.closePort()
