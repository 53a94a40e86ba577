"""Fast Sync Read (Protocol 2.0, 0x8A) in the Dynamixel driver, through the unmodified
dynamixel-sdk against the simulator's Protocol 2.0 engine: which instruction reached the
servos, and the values they hold."""

from __future__ import annotations

import pytest

from servokin.errors import NoReplyError

from helpers import make_protocol_sim as make_sim

from .conftest import driver

SYNC_READ, FAST_SYNC_READ = 0x82, 0x8A


def instructions_seen(sim) -> list[int]:
    """Record the instruction of every packet the simulated servos receive."""
    seen: list[int] = []
    execute = sim.engine.execute

    def recording(packet, bus):
        seen.append(packet.instruction)
        return execute(packet, bus)

    sim.engine.execute = recording
    return seen


def test_positions_of_several_x_series_servos_come_in_one_fast_sync_read():
    sim = make_sim("dxl2", ids=(1, 2, 3))
    for servo_id, ticks in ((1, 1000), (2, 2000), (3, 3000)):
        sim.servo(servo_id).write("Torque_Enable", 0)
        sim.servo(servo_id).set_position(ticks)
    bus = driver(sim)
    seen = instructions_seen(sim)
    assert bus.read_positions([1, 2, 3]) == {1: 1000, 2: 2000, 3: 3000}
    assert bus.sync_read("Present_Temperature", [3, 1]) == {3: 25, 1: 25}
    assert seen == [FAST_SYNC_READ, FAST_SYNC_READ]
    bus.close()


def test_a_missing_servo_is_named_by_the_plain_sync_read_after_the_fast_one():
    sim = make_sim("dxl2", ids=(1, 3))
    bus = driver(sim, retries=0)
    seen = instructions_seen(sim)
    with pytest.raises(NoReplyError) as error:
        bus.read_positions([1, 2, 3])
    assert error.value.servo_id == 2
    assert seen == [FAST_SYNC_READ, SYNC_READ]
    bus.close()


def test_a_hardware_fault_in_the_fast_reply_is_recorded():
    sim = make_sim("dxl2", ids=(1, 2))
    sim.servo(2).inject_fault("overload")
    bus = driver(sim)
    assert set(bus.read_positions([1, 2])) == {1, 2}
    assert bus.reported_faults(2) and not bus.reported_faults(1)
    bus.close()


def test_switched_off_or_on_other_models_the_plain_sync_read_is_used():
    sim = make_sim("dxl2", ids=(1, 2))
    bus = driver(sim)
    bus.fast_sync_read = False
    seen = instructions_seen(sim)
    bus.read_positions([1, 2])
    assert seen == [SYNC_READ]
    bus.close()
    one = make_sim("dxl2", ids=(1,))
    bus = driver(one)
    seen = instructions_seen(one)
    bus.read_positions([1])                      # one servo: nothing to combine
    assert seen == [SYNC_READ]
    bus.close()
