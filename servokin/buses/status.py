"""What a bus reports of a servo: who answered a ping, and its health in units and words."""

from __future__ import annotations

from dataclasses import dataclass

@dataclass(frozen=True)
class ServoInfo:
    """What a ping tells: who answered, and how."""

    servo_id: int
    model_number: int
    model: str | None  # the table's name, or None for a model servokin does not know
    firmware: int | None
    protocol: str
    baud: int


@dataclass(frozen=True)
class ServoStatus:
    """A servo's health and position, decoded into units and words."""

    servo_id: int
    model: str
    position_ticks: int
    temperature_c: float
    voltage_v: float
    load_pct: float | None  # None where the model reports current instead of load
    torque_on: bool
    moving: bool
    hardware_error: int  # raw bits
    faults: tuple[str, ...]  # the bits in words

    @property
    def ok(self) -> bool:
        return not self.hardware_error


#: What a Protocol 2.0 status packet with the alert bit set reports (the bit says only that
#: there is a hardware error): the Dynamixel driver and the mock bus record these words.
P2_ALERT_WORDS = "hardware error (alert bit set; Hardware_Error_Status says which)"
