"""The hardware-safe subset of the driver tests, for a real bus: ``pytest --port /dev/ttyUSB0
tests/buses/test_hardware.py``. Read-only: nothing is written to any servo, torque is never
touched. Skipped without ``--port``."""

from __future__ import annotations

import pytest

from servokin.buses.factory import open_bus
from servokin.errors import PortError

pytestmark = pytest.mark.hardware

SCAN_IDS = range(0, 21)


@pytest.fixture(params=["dxl2", "dxl1", "feetech"])
def real_bus(request, hardware_port):
    try:
        bus = open_bus(hardware_port, request.param)
    except PortError as error:
        pytest.fail(f"cannot open {hardware_port}: {error}")
    yield bus
    bus.close()


def test_every_servo_found_answers_reads_and_status(real_bus):
    found = real_bus.scan(SCAN_IDS)
    for info in found:
        if info.model is None:
            continue                      # a model servokin has no table for
        real_bus.set_model(info.servo_id, info.model)
        assert real_bus.ping(info.servo_id).model_number == info.model_number
        ticks = real_bus.read(info.servo_id, "Present_Position")
        assert real_bus.read_positions([info.servo_id]) == {
            info.servo_id: pytest.approx(ticks, abs=20)}
        status = real_bus.status(info.servo_id)
        assert 0 < status.voltage_v < 30 and -20 < status.temperature_c < 100


def test_an_empty_id_is_no_reply_not_an_error(real_bus):
    found = {info.servo_id for info in real_bus.scan(SCAN_IDS)}
    empty = next(i for i in range(200, 250) if i not in found)
    assert real_bus.ping(empty) is None
