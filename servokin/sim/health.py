"""A simulated servo's hardware faults: the bits latched until a reboot (injected, or a
condition the Shutdown item names), the conditions that hold while they last (input voltage
or temperature outside the servo's limits), the bits of a protection that limits the output
instead of cutting the torque (a Feetech overload: :mod:`.actuation`), and the voltage and
temperature themselves."""

from __future__ import annotations

from typing import Callable

from ..servos import ModelSpec

__all__ = ["Health"]


class Health:
    """The fault state of one servo of model ``spec``."""

    def __init__(self, spec: ModelSpec, voltage: float, temperature: float) -> None:
        self.spec = spec
        self.voltage = float(voltage)
        self.temperature = float(temperature)
        self.latched = 0                       # fault bits kept until reboot
        self.conditions = 0
        self.protection = 0                    # bits of a protection holding the output
        table = spec.fault_table
        self._voltage_bit = 1 << table["voltage"] if "voltage" in table else 0
        self._heat_bit = 1 << table["overheating"] if "overheating" in table else 0

    @property
    def bits(self) -> int:
        """The hardware error bits now set (the model's layout: ``spec.fault_bits``)."""
        return self.latched | self.conditions | self.protection

    def latch(self, names: list[str]) -> None:
        self.latched |= self.spec.fault_mask(names)

    def refresh(self, image_value: Callable[[str], int], shutdown_mask: int) -> int:
        """Work out the conditions from the image's limits; latch those in ``shutdown_mask``;
        the bits now set."""
        conditions = 0
        low = image_value("Min_Voltage_Limit") / 10.0
        high = image_value("Max_Voltage_Limit") / 10.0
        if not low <= self.voltage <= high:
            conditions |= self._voltage_bit
        if self.temperature > image_value("Temperature_Limit"):
            conditions |= self._heat_bit
        self.latched |= conditions & shutdown_mask
        self.conditions = conditions
        return self.latched | self.conditions
