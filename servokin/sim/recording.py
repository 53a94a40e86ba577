"""A simulated servo that keeps every goal it receives, for checks that no goal outside the
calibrated range ever reaches a servo (the controller's property tests, the fault campaign).

The goals are decoded from the bytes that reached the servo (a write, or a Reg Write waiting
for its Action), not taken from what the controller meant to send, so a codec or framing
fault on the way shows up in them.
"""

from __future__ import annotations

from .servo import SimServo


class RecordingServo(SimServo):
    """A :class:`~servokin.sim.servo.SimServo` whose ``goals_received`` lists every
    Goal_Position written or registered, in ticks, in the order they came."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.goals_received: list[int] = []

    def _record(self, address: int, data: bytes) -> None:
        reg = self.spec.register("Goal_Position")
        offset = reg.address - address
        if 0 <= offset and offset + reg.size <= len(data):
            self.goals_received.append(
                reg.decode(data[offset:offset + reg.size], self.spec.byteorder))

    def write_bytes(self, address: int, data: bytes) -> None:
        self._record(address, bytes(data))
        super().write_bytes(address, data)

    def reg_write(self, address: int, data: bytes) -> None:
        self._record(address, bytes(data))
        super().reg_write(address, data)
