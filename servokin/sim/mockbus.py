"""The mock bus: the simulated servos of :mod:`servokin.sim`, reached without bytes.

``mock://`` is servokin's default port: a simulated arm in memory, fast, for trying every
command without hardware and for tests of whole control loops. The servos are the same model
as behind ``sim://`` (:class:`~servokin.sim.servo.SimServo`: control table, motion over time,
EEPROM lock, faults); only the wire is skipped. A servo is reachable when it is at the id
asked for and at the bus's baud rate (:meth:`SimBus.listeners`); two servos at one id answer
together and their replies collide, which the mock reports as a garbled reply.

Each ``mock://`` bus starts afresh: nothing is kept between two runs of servokin.
"""

from __future__ import annotations

import time
from typing import Callable, Mapping

from ..errors import PortError, PortURLError, UsageError
from .bus import SimBus
from .servo import Refused as SimRefused
from .servo import SimServo, offset_servo
from .. import servos as tables
from ..buses.interface import DEFAULT_BAUD, DEFAULT_RETRIES, Bus, Refused, TransientFault
from ..buses.status import P2_ALERT_WORDS

# What a refusal means, in words (the simulator's reasons).
_REFUSAL_WORDS = {
    "access": "access error",
    "length": "data length error",
    "range": "value out of range",
    "limit": "goal outside the position limits",
    "angle": "goal outside the angle limits",
    "locked": "EEPROM is locked",
}


#: what a ``mock://`` URL may say (see :mod:`.port_mock`)
_URL_ITEMS = ("object", "physics", "payload")


def _url_items(extra: str) -> list[tuple[str, str]] | None:
    """The query items of a ``mock://`` URL's tail, or None when it is not a query of the
    items a mock bus takes."""
    import urllib.parse

    if not extra.startswith("?"):
        return None
    items = urllib.parse.parse_qsl(extra[1:], keep_blank_values=True)
    if not items or any(name not in _URL_ITEMS for name, _ in items):
        return None
    return items


class _NoJoints:
    """A calibration with no joints: reading a mock URL's physics= without an arm."""

    joints = ()
    joint_names = ()


_NO_JOINTS = _NoJoints()


class MockBus(Bus):
    """A bus of simulated servos, in memory.

    Without ``sim_bus``, one servo is created for each id of ``models`` (default: ids 1, 2, 3
    of the protocol's default model; ``{}``: none), answering at ``sim_baud`` (default: the
    bus's ``baud``), at ``positions[id]`` ticks (default: the model's centre tick), with
    ``homing_offsets[id]`` in their Homing_Offset register (``positions`` is then what they
    read, the offset applied), more items ``registers[id]`` in their image (a joint's second
    servo's Secondary_ID and Drive_Mode), and an object at ``objects[id]`` ticks that the
    servo cannot pass (see :meth:`SimServo.place_object`). Pass
    ``sim_bus`` to share a simulated bus with a test (to move servos by hand, inject faults,
    or use a manual clock).
    """

    def __init__(self, port: str = "mock://", *, protocol: str, baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES,
                 models: Mapping[int, str | tables.ModelSpec] | None = None,
                 sim_bus: SimBus | None = None, positions: Mapping[int, float] | None = None,
                 sim_baud: int | None = None,
                 homing_offsets: Mapping[int, int] | None = None,
                 objects: Mapping[int, float] | None = None,
                 registers: Mapping[int, Mapping[str, int]] | None = None,
                 physics: bool | None = None, arm_load=None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        extra = str(port)[len("mock://"):] if str(port).startswith("mock://") else ""
        items = _url_items(extra)
        if items is not None and (objects is not None or all(n != "object" for n, _ in items)):
            # mock://?object=JOINT:VALUE: the joints are the calibration's, so the command
            # line reads it and passes ``objects`` (ticks by servo id); physics= and
            # payload= likewise (port_mock.mock_bus_options)
            if physics is None and arm_load is None:
                from .port_mock import mock_bus_options

                physics = mock_bus_options(_NO_JOINTS, {}, str(port)).get("physics")
            extra = ""
        if extra:
            # like sim://, which refuses an option it does not know: "mock://?x=1" was
            # accepted and the ?x=1 silently ignored
            raise PortURLError(f"{port}: mock:// takes no name and no options but "
                               f"object=JOINT:VALUE from the command line (got {extra!r}); "
                               "sim://NAME?OPTIONS is the simulated bus that does",
                               port=str(port))
        if physics is None:
            physics = arm_load is not None and arm_load.has_masses
        super().__init__(port, protocol=protocol, baud=baud, retries=retries, models=models)
        if sim_bus is None:
            from .port_mock import motion_class_for

            wanted = models if models is not None else {
                i: tables.DEFAULT_MODELS[protocol] for i in (1, 2, 3)}
            servos = []
            for servo_id, spec in wanted.items():
                spec = tables.model(spec) if isinstance(spec, str) else spec
                servos.append(offset_servo(
                    spec, servo_id, baud=sim_baud or baud, clock=clock,
                    position=(positions or {}).get(servo_id),
                    homing_offset=(homing_offsets or {}).get(servo_id),
                    registers=(registers or {}).get(servo_id),
                    motion_class=motion_class_for(physics)))
            placed = objects or {}
            for servo in servos:
                if servo.id in placed:
                    servo.place_object(placed[servo.id])
            if physics and arm_load is not None:
                arm_load.attach(servos)
            sim_bus = SimBus(protocol, servos, host_baud=baud)
        elif sim_bus.protocol != protocol:
            raise ValueError(f"the simulated bus speaks {sim_bus.protocol}, not {protocol}")
        self.sim = sim_bus

    # -- primitives -------------------------------------------------------------------------

    def _open(self) -> None:
        if self.sim.unplugged:
            raise PortError(f"cannot open {self.port}: the simulated adapter is unplugged",
                            port=self.port)
        self.sim.host_baud = self.baud

    def _close(self) -> None:
        pass

    def _check_plugged(self) -> None:
        if self.sim.unplugged:
            raise PortError(f"{self.port} vanished (the simulated adapter was unplugged)",
                            port=self.port, hint="plug it back in and run the command again")

    def _one(self, servo_id: int) -> SimServo:
        self._check_plugged()
        self.sim.instruction_heard()
        servos = self.sim.listeners(servo_id)
        if not servos:
            raise TransientFault("no reply (there is no status packet)")
        if len(servos) > 1:
            self.sim.collisions += 1
            raise TransientFault(f"garbled reply: {len(servos)} servos answer at id {servo_id}")
        servo = servos[0]
        # What the servo's status packet would report (as the drivers record it).
        bits = servo.fault_bits
        if not bits:
            self._note_faults(servo_id, ())
        elif self.protocol == "dxl2":
            self._note_faults(servo_id, (P2_ALERT_WORDS,))
        else:
            self._note_faults(servo_id, servo.spec.fault_words(bits))
        return servo

    def _ping(self, servo_id: int) -> tuple[int, int | None]:
        servo = self._one(servo_id)
        return servo.read("Model_Number"), servo.read("Firmware_Version")

    def _read(self, servo_id: int, reg: tables.Register) -> int:
        servo = self._one(servo_id)
        try:
            return servo.read(reg.name)
        except SimRefused as refusal:
            raise Refused(_REFUSAL_WORDS[refusal.reason]) from None

    def _follow(self, servo_id: int, reg: tables.Register, value: int, *,
                registered: bool = False) -> None:
        """The servos following ``servo_id`` through their Secondary ID get the bytes of the
        write too, whatever the servo at the id does with them (see :mod:`.bus`)."""
        self._check_plugged()
        data = reg.encode(value, self.spec(servo_id).byteorder)
        self.sim.shadow_write(servo_id, reg.address, data, registered=registered)

    def _write(self, servo_id: int, reg: tables.Register, value: int) -> None:
        self._follow(servo_id, reg, value)
        servo = self._one(servo_id)
        try:
            servo.write(reg.name, value)
        except SimRefused as refusal:
            detail = f" ({refusal.detail})" if refusal.detail else ""
            raise Refused(_REFUSAL_WORDS[refusal.reason] + detail) from None

    def _sync_write(self, reg: tables.Register, values: dict[int, int]) -> None:
        # A broadcast: servos that are missing or refuse stay silent, as on a real bus; an
        # unplugged adapter cannot send it at all.
        self._check_plugged()
        self.sim.instruction_heard()
        for servo_id, value in values.items():
            for servo in self.sim.listeners(servo_id):
                try:
                    servo.write(reg.name, value)
                except SimRefused:
                    pass
            self._follow(servo_id, reg, value)

    def _reg_write(self, servo_id: int, reg: tables.Register, value: int) -> None:
        self._follow(servo_id, reg, value, registered=True)
        servo = self._one(servo_id)
        try:
            servo.reg_write(reg.address, reg.encode(value, servo.spec.byteorder))
        except SimRefused as refusal:
            raise Refused(_REFUSAL_WORDS[refusal.reason]) from None

    def _action(self, servo_id: int | None) -> None:
        if servo_id is None:
            self.sim.instruction_heard()
            for servo in self.sim.hearing():
                servo.action()
            return
        self._check_plugged()
        self.sim.shadow_action(servo_id)
        done = self._one(servo_id).action()
        if not done and self.protocol != "feetech":
            raise Refused("instruction error (Action without a Reg Write)")

    @property
    def can_reboot(self) -> bool:
        # as the drivers: Protocol 2.0 and Feetech have Reboot, Protocol 1.0 has not
        return self.protocol in ("dxl2", "feetech")

    def _reboot(self, servo_id: int) -> None:
        if not self.can_reboot:
            super()._reboot(servo_id)
        self._one(servo_id).reboot()

    def _factory_reset(self, servo_id: int, keep_id: bool, keep_baud: bool) -> None:
        # as the drivers: Protocol 2.0 resets with or without ID and rate, Protocol 1.0
        # always with them, Feetech has no reset in its SDK
        if self.protocol == "feetech":
            super()._factory_reset(servo_id, keep_id, keep_baud)
        if self.protocol == "dxl1" and (keep_id or keep_baud):
            raise UsageError("a Protocol 1.0 factory reset also resets the servo's id to 1 "
                             "and its baud rate: it cannot keep them")
        if keep_baud and not keep_id:
            raise UsageError("Protocol 2.0's factory reset can keep the baud rate only "
                             "together with the id")
        self._one(servo_id).factory_reset(keep_id=keep_id, keep_baud=keep_baud)

    def _last_error_flags(self, servo_id: int) -> int:
        return self._one(servo_id).fault_bits
