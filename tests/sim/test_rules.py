"""The family rules, one class per servo family, chosen from the model spec; and the hooks a
family can override (the register-write hook, the position-offset hook)."""

from __future__ import annotations

import dataclasses

import pytest

from servokin import servos as tables
from servokin.sim import ManualClock, Refused, SimServo
from servokin.sim.rules import RULES, StsRules, XSeriesRules, rules_for


@pytest.mark.parametrize("spec", list(tables.MODELS.values()), ids=lambda s: s.name)
def test_every_model_has_the_rules_of_its_family(spec):
    rules = rules_for(spec)
    assert rules.family == spec.family and type(rules) is RULES[spec.family]


def test_a_model_of_an_unknown_family_is_refused_when_its_table_is_built():
    with pytest.raises(ValueError, match="family must be one of"):
        dataclasses.replace(tables.XL430_W250, family="nonesuch")


def test_current_based_position_moves_like_extended_position():
    clock = ManualClock()
    servo = SimServo(tables.XL330_M288, 1, clock=clock, position=2048)
    servo.write("Operating_Mode", 5)
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 2048 + 4096 + 100)            # beyond one turn: allowed
    clock.advance(10)
    assert servo.read("Present_Position") == 2048 + 4096 + 100


def test_the_xl320_eeprom_is_not_locked_by_the_torque_but_goals_keep_the_limits():
    servo = SimServo(tables.XL_320, 1)
    servo.write("Torque_Enable", 1)
    servo.write("Return_Delay_Time", 10)                       # EEPROM, torque on
    servo.write("Torque_Enable", 0)
    servo.write("Max_Position_Limit", 600)
    servo.write("Torque_Enable", 1)
    with pytest.raises(Refused) as refused:
        servo.write("Goal_Position", 700)
    assert refused.value.reason == "limit"


def test_the_x_series_eeprom_is_locked_by_the_torque():
    servo = SimServo(tables.XM430_W350, 1)
    servo.write("Torque_Enable", 1)
    with pytest.raises(Refused) as refused:
        servo.write("Current_Limit", 500)
    assert refused.value.reason == "access"


def test_a_register_write_hook_slots_in():
    """A rule added by subclassing a family (as a watchdog or a homing rule would be)."""
    seen = []

    class Watching(XSeriesRules):
        def on_write(self, servo, reg, value):
            seen.append((reg.name, value))
            return super().on_write(servo, reg, value)

    servo = SimServo(tables.XL430_W250, 1)
    servo.rules = Watching(servo.spec)
    servo.write("Bus_Watchdog", 5)
    assert seen == [("Bus_Watchdog", 5)] and servo.read("Bus_Watchdog") == 5


def test_the_position_offset_hook_gives_the_present_position():
    class Doubled(StsRules):
        def position_offset(self, servo):
            return 2 * super().position_offset(servo)

    servo = SimServo(tables.STS3215, 1, position=2000)
    servo.rules = Doubled(servo.spec)
    servo.poke("Homing_Offset", 100)
    assert servo.read("Present_Position") == 2000 - 2 * 100      # STS: actual - offset
