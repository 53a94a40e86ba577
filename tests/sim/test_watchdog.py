"""The simulated Bus Watchdog (DYNAMIXEL X, item 98), on the servo and through the driver."""

from __future__ import annotations

import pytest

from servokin import servos as tables
from servokin.buses.factory import open_bus
from servokin.errors import RefusedError
from servokin.sim import BUSES, SimBus, SimServo
from servokin.sim.servo import ManualClock, Refused


@pytest.fixture
def clock():
    return ManualClock(100.0)


def moving_servo(clock, units: int) -> SimServo:
    servo = SimServo(tables.XL430_W250, 1, baud=1_000_000, clock=clock, position=1000)
    servo.write("Bus_Watchdog", units)
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 3000)
    return servo


def test_the_servo_stops_when_no_packet_came_for_the_watchdog_time(clock):
    servo = moving_servo(clock, units=5)               # 100 ms
    clock.advance(0.05)
    servo.heard_packet()                               # the host is alive at +50 ms
    clock.advance(0.08)
    assert servo.watchdog_tripped_at is None           # 80 ms since: still within 100
    clock.advance(0.5)                                 # the host died
    stopped_at = servo.position
    assert servo.watchdog_tripped_at == pytest.approx(100.0 + 0.05 + 0.1)
    assert servo.read("Bus_Watchdog") == -1
    assert servo.goal == stopped_at                    # it holds where it stopped
    assert 1000 < stopped_at < 3000
    clock.advance(1.0)
    assert servo.position == stopped_at
    assert servo.torque                                # it holds; torque stays on


def test_goals_are_refused_until_the_host_clears_the_watchdog(clock):
    servo = moving_servo(clock, units=2)
    clock.advance(0.2)
    with pytest.raises(Refused) as refused:
        servo.write("Goal_Position", 2000)
    assert refused.value.reason == "range"
    with pytest.raises(Refused):
        servo.write("Bus_Watchdog", -1)                # the servo's own value, not the host's
    servo.write("Bus_Watchdog", 0)
    servo.write("Goal_Position", 2000)
    clock.advance(1.0)
    assert servo.position == 2000                      # watchdog off: no more trips


def test_no_watchdog_without_torque_or_when_off(clock):
    servo = SimServo(tables.XL430_W250, 1, baud=1_000_000, clock=clock)
    servo.write("Bus_Watchdog", 1)
    clock.advance(5.0)
    assert servo.watchdog_tripped_at is None           # torque off: not watching
    servo.write("Bus_Watchdog", 0)
    servo.write("Torque_Enable", 1)
    clock.advance(5.0)
    assert servo.watchdog_tripped_at is None           # 0: off


def test_every_packet_on_the_bus_feeds_it_and_the_driver_sees_the_refusal(clock):
    servos = [SimServo(tables.XL430_W250, i, baud=1_000_000, clock=clock) for i in (1, 2)]
    sim = SimBus("dxl2", servos)
    BUSES.add("watchdog", sim)
    try:
        bus = open_bus("sim://watchdog", "dxl2", latency_ms=1)
        for i in (1, 2):
            bus.write(i, "Bus_Watchdog", 5)
            bus.write(i, "Torque_Enable", 1)
        for _ in range(40):                            # 2 s of traffic to servo 1 only
            clock.advance(0.05)
            bus.read(1, "Present_Position")
        assert all(s.watchdog_tripped_at is None for s in servos)
        clock.advance(0.2)                             # silence
        assert bus.read(2, "Bus_Watchdog") == -1
        with pytest.raises(RefusedError, match="data range"):
            bus.write(2, "Goal_Position", 1000)
        bus.write(2, "Bus_Watchdog", 0)
        bus.write(2, "Goal_Position", 1000)
        assert sim.servo(2).goal == 1000
        bus.close()
    finally:
        BUSES.reset()
