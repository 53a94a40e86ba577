"""One simulated servo: a control-table image built from :mod:`servokin.servos`, plus
motion that follows a clock, plus the rules real servos enforce. No bytes on a wire here: the
protocol engines (and the mock bus) call this API.

    servo = SimServo(tables.XL430_W250, servo_id=1)
    servo.write("Torque_Enable", 1)           # checked like a write from the host
    servo.write("Goal_Position", 3000)
    servo.read("Present_Position")            # moves with the clock
    servo.write("ID", 5)                      # -> Refused("access"): EEPROM, torque is on
    servo.poke("Temperature_Limit", 60)       # unchecked, for setting up a test
    servo.set_position(1000)                  # a hand moving the arm (torque off only)
    servo.sweep(1000, 3000, 2.0)              # a hand turning it over 2 s (torque off only)
    servo.inject_fault("overload")            # alert; torque cut when Shutdown says so
    servo.reboot()                            # clears latched faults, RAM to defaults

Rules by family: what the firmware of the model's family does (refusals and their reasons,
clamping, EEPROM locks, offsets, modes) is one class per family in :mod:`servokin.sim.rules`,
chosen from ``spec.family``; this class holds the image, the clock and the faults, and asks
its rules at each decision. In short: X series refuse EEPROM writes while the torque is on,
values outside a range and goals outside the position limits; AX refuse EEPROM writes once
Lock is set; Feetech clamp instead of refusing, and EEPROM writes made while Lock = 1 act at
once but are lost at :meth:`power_cycle`.

Motion: the shaft is the motion model's (:mod:`servokin.sim.motion`; the ideal one by
default, ``motion_class`` another). Positions cross between two frames: the shaft's own
count (``actual``) and what Present Position reads (the rules' offset, direction and what the
sensor can report); goals, objects and hands are given in present-position ticks and become
shaft ticks here. The servos that carry one arm move together (:attr:`SimServo.lockstep`,
:mod:`.lockstep`): bringing one of them up to now brings them all.

The other parts: :mod:`.image` holds the bytes (and what survives a power cycle),
:mod:`.writes` checks a write, :mod:`.readings` computes what the servo reports,
:mod:`.health` keeps the faults, :mod:`.instructions` carries out Reboot, Factory Reset,
Backup and the others.

Indirect addressing (X series): Indirect Data N reads and writes the item at Indirect
Address N.

Faults: :meth:`inject_fault` latches a fault bit until :meth:`reboot`; input voltage and
temperature outside their limits set their bits while the condition lasts. A bit that is also
set in the Shutdown item cuts the torque, latches, and keeps the torque off until a reboot
(or power cycle) finds the condition gone.

Bus Watchdog (X series, item 98): see :mod:`servokin.sim.watchdog`; the bus tells each servo
of every instruction packet it hears (:meth:`SimServo.heard_packet`).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Callable, Mapping

from ..servos import ModelSpec, Register
from .health import Health
from .image import ControlImage
from .handling import ServoHands
from .instructions import ServoInstructions
from .motion import IdealMotion
from .readings import Readings
from .rules import GOAL_ITEMS, REFUSALS, FamilyRules, Refused, rules_for
from .watchdog import TRIPPED, BusWatchdog
from .writes import plan_write

if TYPE_CHECKING:
    from .lockstep import Lockstep

__all__ = ["Clock", "ManualClock", "REFUSALS", "Refused", "SimServo", "offset_servo"]

Clock = Callable[[], float]

_ROOM_TEMPERATURE_C = 25.0

#: the items of a write that changes only the goal (see SimServo._apply)
_GOAL_ONLY = frozenset({"Goal_Position"})


class ManualClock:
    """A clock for tests: time stands still until :meth:`advance` (seconds)."""

    def __init__(self, start: float = 0.0) -> None:
        self.now = float(start)

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> float:
        self.now += float(seconds)
        return self.now


class SimServo(ServoInstructions, ServoHands):
    """A simulated servo of model ``spec`` at ``servo_id`` (any value 0..253, duplicates on a
    bus allowed), answering at ``baud`` bits per second (``None``: the model's factory rate).
    ``position`` is the present position at power-on (default: the centre tick); ``voltage``
    (volts, default the model's nominal) and ``temperature`` (°C) can be changed later.
    ``clock`` returns seconds (default ``time.monotonic``); inject a :class:`ManualClock` to
    test moves over time. ``motion_class`` builds the motion model from the shaft's start
    position (default :class:`~servokin.sim.motion.IdealMotion`; the firmware's loop, motor and
    protections: :class:`~servokin.sim.actuation.PhysicalMotion`).
    """

    def __init__(self, spec: ModelSpec, servo_id: int = 1, *, baud: int | None = None,
                 position: float | None = None, voltage: float | None = None,
                 temperature: float = _ROOM_TEMPERATURE_C, clock: Clock = time.monotonic,
                 motion_class: Callable[[float], IdealMotion] = IdealMotion) -> None:
        self.spec = spec
        self._clock = clock
        self._regs = spec.registers
        self._eeprom_size = spec.eeprom_size
        self.rules: FamilyRules = rules_for(spec)
        self.image = ControlImage(spec)
        self.memory = self.image.memory
        self._get = self.image.get                # bound once: the hot paths read through it
        self._set_raw = self.image.set
        self.motion = motion_class(float(spec.center_tick if position is None else position))
        self.motion.bind(self)
        #: the servos this one moves with as one mechanical system (set by the arm's load,
        #: :meth:`ArmLoad.attach <servokin.sim.armload.ArmLoad.attach>`), or None
        self.lockstep: Lockstep | None = None
        self._t = clock()
        self._t0 = self._t
        self.health = Health(spec, spec.nominal_voltage if voltage is None else voltage,
                             temperature)
        self._pending: tuple[int, bytes] | None = None
        #: the speed of a time-based profile's move (ticks/s), set by the rules
        self.timed_speed: float | None = None
        self._indirect: dict[int, int] = {}
        self._direction = 1
        self._offset = 0.0
        self._target = self.motion.position
        self._watchdog = BusWatchdog(self._t) if "Bus_Watchdog" in self._regs else None
        self._configure()
        self._readings = Readings(self)
        self.poke("ID", servo_id)
        if baud is not None:
            self.poke("Baud_Rate", spec.baud_code(baud))
        self._persist_eeprom(force=True)
        self._power_on_ram()

    def _power_on_ram(self) -> None:
        """RAM to its power-on state: defaults, goal = present position, torque off."""
        self.image.load_defaults(range(self._eeprom_size, self.spec.memory_size))
        if "Max_Torque" in self._regs and "Torque_Limit" in self._regs:
            self._set_raw("Torque_Limit", self._get("Max_Torque"))
        self._pending = None
        self.motion.stop()
        self.timed_speed = None
        if self._watchdog is not None:
            self._watchdog.set_units(0, self._t)
        self._configure()
        self._set_raw("Goal_Position", self._clamp_goal(round(self._present())))
        self._configure()
        self._refresh_faults()

    # -- settings cached from the image (recomputed after every write) ----------------------

    def _configure(self) -> None:
        spec, rules = self.spec, self.rules
        self._id = self._get("ID")
        self._baud = spec.baud_rate(self._get("Baud_Rate"))
        self._srl = self._get("Status_Return_Level")
        self._return_delay_s = self._get("Return_Delay_Time") * 2e-6
        self._torque_reg = self._get("Torque_Enable")
        self._shutdown_mask = self._get("Shutdown") if "Shutdown" in self._regs else 0
        self._min_limit = self._get("Min_Position_Limit")
        self._max_limit = self._get("Max_Position_Limit")
        self._goal = self._get("Goal_Position")
        self._mode = rules.operating_mode(self)
        self._direction = rules.direction(self)
        self._offset = rules.position_offset(self)      # X series: depends on the mode
        self._torque_by_goal = rules.torque_on_by_goal(self)
        self._target = self.shaft_ticks_for(self._goal)
        self.motion.configure(rules.motion(self))
        self._indirect = dict(rules.indirect_map(self))

    # -- what the family rules read and set -------------------------------------------------

    def image_value(self, name: str) -> int:
        """An item's value as the image holds it now (no motion update, no rules)."""
        return self._get(name)

    def store(self, name: str, value: int) -> None:
        """Set an item in the image, nothing else (the rules' side effects)."""
        self._set_raw(name, value)

    @property
    def mode(self) -> str:
        """``"position"``, ``"extended"``, ``"velocity"`` or ``"hold"`` (see the rules)."""
        return self._mode

    @property
    def position_limits(self) -> tuple[int, int]:
        """(Min_Position_Limit, Max_Position_Limit) as the image holds them."""
        return self._min_limit, self._max_limit

    @property
    def torque_register(self) -> int:
        """Torque_Enable as stored (Feetech: 2 is damping)."""
        return self._torque_reg

    @property
    def offset(self) -> float:
        """Ticks added to the (directed) actual position to give the present position."""
        return self._offset

    @property
    def actual(self) -> float:
        """The shaft's position in ticks of its own count, before direction and offset."""
        return self.motion.position

    def stop(self) -> None:
        """Drop the velocity at once (torque just enabled: the move starts from rest)."""
        self.motion.stop()

    def shaft_ticks_for(self, present: float) -> float:
        """The shaft position at which Present Position reads ``present``, in the turn the
        shaft is in now."""
        return self.motion.position + self._direction * (present - self._present())

    # -- motion ----------------------------------------------------------------------------

    def _present(self) -> float:
        return self.rules.present_position(
            self, self._direction * self.motion.position + self._offset)

    @property
    def torque(self) -> bool:
        """Torque on (Feetech damping mode 2 counts as off: the shaft can be moved)."""
        return self._torque_reg == 1

    def _advance(self) -> None:
        lockstep = self.lockstep
        if lockstep is not None:
            lockstep.advance_to(self._clock())
        else:
            self.advance_alone(self._clock())

    def advance_alone(self, now: float) -> None:
        """Move this servo's shaft, and nothing else, up to ``now`` (the Bus Watchdog
        expiring on the way)."""
        dog = self._watchdog
        if dog is not None:
            due = dog.due(self.torque)
            if due is not None and now >= due:
                self._move(due)
                self._trip_watchdog(dog, due)
        self._move(now)

    def _move(self, now: float) -> None:
        dt = now - self._t
        if dt <= 0:
            return
        self._t = now
        self.motion.advance(dt, now, self._mode, self._target, self._torque_reg == 1)

    # -- what a lockstep (the servos of one arm, :mod:`.lockstep`) moves --------------------

    @property
    def time_s(self) -> float:
        """The time (the servo's clock, seconds) its shaft has been moved up to."""
        return self._t

    def moved_to(self, now: float) -> None:
        """The shaft was moved up to ``now`` from outside (by the servo's lockstep)."""
        if now > self._t:
            self._t = now

    @property
    def target_shaft_ticks(self) -> float:
        """Where the goal puts the shaft, in ticks of its own count."""
        return self._target

    def watchdog_due(self) -> float | None:
        """When the Bus Watchdog expires if no packet comes (None: it is not watching)."""
        dog = self._watchdog
        return None if dog is None else dog.due(self.torque)

    def trip_watchdog(self, at: float) -> None:
        """The Bus Watchdog expired at ``at`` (the shaft moved up to then)."""
        if self._watchdog is not None:
            self._trip_watchdog(self._watchdog, at)

    def _trip_watchdog(self, dog: BusWatchdog, at: float) -> None:
        """The Bus Watchdog expired at ``at``: the servo stops where it is."""
        dog.trip(at)
        self._set_raw("Goal_Position", self._clamp_goal(round(self._present())))
        self._set_raw("Bus_Watchdog", TRIPPED)
        self.motion.stop()
        self._configure()

    def heard_packet(self) -> None:
        """An instruction packet reached this servo (for the Bus Watchdog)."""
        if self._watchdog is not None:
            self._advance()
            self._watchdog.heard(self._clock())

    @property
    def watchdog_tripped_at(self) -> float | None:
        """When the Bus Watchdog expired (on the servo's clock), or None."""
        if self._watchdog is None:
            return None
        self._advance()
        return self._watchdog.tripped_at

    # -- what the readings compute (the motion brought up to now by the read) ---------------

    def present_now(self) -> float:
        return self._present()

    @property
    def direction(self) -> int:
        """+1, or -1 where the present position counts the shaft's turn the other way."""
        return self._direction

    @property
    def velocity_ticks_s_now(self) -> float:
        """Present velocity in ticks/s as Present_Velocity counts it (direction applied)."""
        return self._direction * self.motion.velocity

    @property
    def moving_now(self) -> bool:
        return self.motion.moving_toward(self._target, self._mode, self._torque_reg == 1)

    @property
    def clock(self) -> Clock:
        """The clock the servo's motion follows (seconds)."""
        return self._clock

    @property
    def uptime_s(self) -> float:
        return self._clock() - self._t0

    def pressing_ticks(self) -> float:
        """How far (signed ticks) the goal lies beyond an object the shaft rests against."""
        if self._mode not in ("position", "extended"):
            return 0.0
        return self._direction * self.motion.pressing_ticks(self._target)

    # -- faults ----------------------------------------------------------------------------

    def _refresh_faults(self) -> None:
        bits = self.health.refresh(self._get, self._shutdown_mask)
        if bits & self._shutdown_mask and self._torque_reg == 1:
            self._set_raw("Torque_Enable", 0)
            self._torque_reg = 0
            self.motion.stop()

    @property
    def fault_bits(self) -> int:
        """The hardware error bits now set (the model's layout: ``spec.fault_bits``)."""
        return self.health.bits

    @property
    def faults(self) -> tuple[str, ...]:
        return self.spec.fault_names(self.health.bits)

    @property
    def shut_down(self) -> bool:
        """A fault listed in Shutdown is set: the torque is cut until a reboot (a protection
        that only limits the output does not count)."""
        health = self.health
        return bool((health.latched | health.conditions) & self._shutdown_mask)

    def inject_fault(self, name: str) -> None:
        """Latch a hardware fault (``"overload"``, ``"overheating"``, ``"voltage"``, ...)."""
        self._advance()
        self.health.latch([name])
        self._refresh_faults()

    def set_voltage(self, volts: float) -> None:
        self.health.voltage = float(volts)
        self._refresh_faults()

    def set_temperature(self, celsius: float) -> None:
        self.health.temperature = float(celsius)
        self._refresh_faults()

    @property
    def voltage(self) -> float:
        return self.health.voltage

    @property
    def temperature(self) -> float:
        return self.health.temperature

    # -- identity and state ------------------------------------------------------------------

    @property
    def id(self) -> int:
        return self._id

    @property
    def baud(self) -> int:
        """Bits per second this servo listens and answers at."""
        return self._baud

    @property
    def return_delay_s(self) -> float:
        """Return Delay Time in seconds (2 us per unit)."""
        return self._return_delay_s

    @property
    def status_return_level(self) -> int:
        return self._srl

    @property
    def position(self) -> int:
        """Present position in ticks (what Present_Position reads)."""
        self._advance()
        return round(self._present())

    @property
    def shaft_ticks(self) -> float:
        """Where the shaft is now, in ticks of its own count (before direction and offset)."""
        self._advance()
        return self.motion.position

    @property
    def velocity_ticks_s(self) -> float:
        self._advance()
        return self.velocity_ticks_s_now

    @property
    def moving(self) -> bool:
        self._advance()
        return self.moving_now

    def fold_into_turn(self) -> None:
        """Move the shaft's count into the turn the present position reads in (no motion)."""
        present = (self._direction * self.motion.position + self._offset) % self.spec.positions
        self.motion.position = self._direction * (present - self._offset)
        self._target = self.shaft_ticks_for(self._goal)

    @property
    def goal(self) -> int:
        return self._goal

    # -- reading and writing as the host does ------------------------------------------------

    def read_bytes(self, address: int, length: int) -> bytes:
        """``length`` bytes of the image from ``address`` (unused bytes read 0)."""
        if address < 0 or length < 0 or address + length > len(self.memory):
            raise Refused("access", f"{address}+{length} outside the table")
        self._refresh(address, address + length)
        data = bytearray(self.memory[address:address + length])
        if self._indirect:
            for at in range(address, address + length):
                target = self._indirect.get(at)
                if target is not None:
                    data[at - address] = self._indirect_byte(target)
        return bytes(data)

    def _refresh(self, start: int, end: int) -> None:
        self._advance()
        self._readings.refresh(start, end)

    def _indirect_byte(self, target: int) -> int:
        if not 0 <= target < len(self.memory):
            return 0
        self._refresh(target, target + 1)
        return self.memory[target]

    def read(self, name: str) -> int:
        """A register's value, decoded."""
        reg = self.spec.register(name)
        return reg.decode(self.read_bytes(reg.address, reg.size), self.spec.byteorder)

    def write_bytes(self, address: int, data: bytes) -> None:
        """Write as the host does; raises :class:`Refused` and changes nothing when the servo
        would refuse (several items are written all or nothing)."""
        self._advance()
        plan = self._check_write(address, bytes(data))
        self._apply(plan)

    def write(self, name: str, value: int) -> None:
        reg = self.spec.register(name)
        self.write_bytes(reg.address, reg.encode(value, self.spec.byteorder))

    @property
    def indirect_links(self) -> Mapping[int, int]:
        """Indirect Data address -> the address it stands for, as the image holds them."""
        return self._indirect

    @property
    def watchdog(self) -> BusWatchdog | None:
        return self._watchdog

    def _check_write(self, address: int, data: bytes) -> list[tuple[Register, int]]:
        return plan_write(self, address, data)

    def _apply(self, plan: list[tuple[Register, int]]) -> None:
        spec, rules = self.spec, self.rules
        if len(plan) == 1 and plan[0][0].name == "Goal_Position" \
                and plan[0][0].address >= self._eeprom_size:
            self._apply_goal(*plan[0])
            return
        eeprom_before = bytes(self.memory[:self._eeprom_size])
        names = set()
        for reg, value in plan:
            value = rules.on_write(self, reg, value)
            self.memory[reg.address:reg.end] = reg.encode(value, spec.byteorder)
            names.add(reg.name)
            if reg.name == "Bus_Watchdog" and self._watchdog is not None:
                self._watchdog.set_units(value, self._t)
            if reg.name == "Torque_Enable" and value == 1 and self._watchdog is not None:
                self._watchdog.heard(self._t)        # watching starts with torque on
        if self.memory[:self._eeprom_size] != eeprom_before:
            self._persist_eeprom()
        rules.after_write(self, names)
        self._configure()
        if self._torque_by_goal and not self._torque_reg and not names.isdisjoint(GOAL_ITEMS):
            self._torque_on_by_goal()
        self._refresh_faults()

    def _apply_goal(self, reg: Register, value: int) -> None:
        """:meth:`_apply` of a write of the goal alone (a stream of goals: the hot path).
        Nothing of the configuration depends on the goal but the goal itself and, with a
        time-based profile, the speed; the EEPROM and the fault conditions do not change."""
        value = self.rules.on_write(self, reg, value)
        self.memory[reg.address:reg.end] = reg.encode(value, self.spec.byteorder)
        timed_before = self.timed_speed
        self.rules.after_write(self, _GOAL_ONLY)
        self._goal = self._get("Goal_Position")
        self._target = self.shaft_ticks_for(self._goal)
        if self.timed_speed != timed_before:
            self.motion.configure(self.rules.motion(self))
        if self._torque_by_goal and not self._torque_reg:
            self._torque_on_by_goal()

    def _torque_on_by_goal(self) -> None:
        """A goal arrived with the torque off and Torque On by Goal Update set."""
        self.write_bytes(self._regs["Torque_Enable"].address, b"\x01")

    def poke(self, name: str, value: int) -> None:
        """Set an item without the servo's rules (setting up a test); side effects apply."""
        reg = self.spec.register(name)
        self._advance()
        self.memory[reg.address:reg.end] = reg.encode(value, self.spec.byteorder)
        if reg.address < self._eeprom_size:
            self._persist_eeprom()
        self._configure()
        self._refresh_faults()

    def poke_bytes(self, address: int, data: bytes) -> None:
        """Set raw bytes of the image without the servo's rules."""
        self._advance()
        self.memory[address:address + len(data)] = data
        if address < self._eeprom_size:
            self._persist_eeprom()
        self._configure()
        self._refresh_faults()

    def _persist_eeprom(self, force: bool = False) -> None:
        if force or self.rules.eeprom_persists(self):
            self.image.persist()

    def _clamp_goal(self, value: int) -> int:
        if self._mode != "position":
            return value
        return max(self._min_limit, min(self._max_limit, value))

    def __repr__(self) -> str:
        return (f"SimServo({self.spec.name}, id={self.id}, baud={self.baud}, "
                f"torque={'on' if self.torque else 'off'}, position={self.position}, "
                f"faults={list(self.faults)})")


def offset_servo(spec: ModelSpec, servo_id: int, *, baud: int | None,
                 position: float | None, homing_offset: int | None,
                 clock: Clock = time.monotonic,
                 servo_class: type[SimServo] | None = None,
                 registers: Mapping[str, int] | None = None,
                 motion_class: Callable[[float], IdealMotion] = IdealMotion) -> SimServo:
    """A simulated servo whose Homing_Offset register holds ``homing_offset`` (as calibrated
    by LeRobot) and that reads ``position`` with that offset applied. An X-series servo is put
    in extended position mode when the offset is beyond the +-1024 its position mode honours,
    as LeRobot configures its Dynamixel arms. ``registers``: more items its image holds (by
    name: a second servo's Secondary_ID and Drive_Mode), ``position`` still what it reads.
    ``servo_class``: a :class:`SimServo` subclass to build (default SimServo);
    ``motion_class`` its motion model."""
    servo = (servo_class or SimServo)(spec, servo_id, baud=baud, clock=clock, position=position,
                                      motion_class=motion_class)
    if homing_offset is not None or registers:
        present = servo.position
        if homing_offset is not None:
            if spec.protocol == "dxl2" and abs(homing_offset) > 1024:
                servo.poke("Operating_Mode", 4)
            servo.poke("Homing_Offset", homing_offset)
        for name, value in (registers or {}).items():
            servo.poke(name, value)
        servo.set_position(present)
    return servo
