"""What ``mock://`` means to servokin: the simulator's in-memory bus (:mod:`.mockbus`).

URL form::

    mock://[?object=JOINT:VALUE[,JOINT:VALUE...]][&physics=0|1][&payload=KG]

- no name and no other option: each opening makes its own simulated servos, the calibration's
  (its ids and models), and nothing is kept after the process ends;
- ``object=JOINT:VALUE``: an object the joint's shaft cannot pass at VALUE, in the joint's
  own unit (what a gripper closes on); that joint starts open, at the upper end of its
  range, with the object between its jaws. ``object=`` alone names none;
- ``physics=0|1``: the servos as their firmware runs them, carrying the arm's weight
  (:mod:`.actuation`, :mod:`.armload`), or ideal; default 1 when the arm has masses;
- ``payload=KG``: a mass at the arm's default tip (default the arm file's ``payload_kg``).

The servos an opening creates start at the arm's rest pose (as far as the calibrated ranges
allow), holding the Homing_Offset the calibration names, as if it had calibrated them. Setup on
``mock://`` is a simulated bench: a brand-new servo is plugged in for each joint in turn.

Registered with the port layer as :data:`HANDLER` (:data:`servokin.portspec.SCHEME_HANDLERS`).
"""

from __future__ import annotations

import math
import time
import urllib.parse
from typing import Any, Callable, Mapping

from .. import servos as tables
from ..errors import UsageError
from ..portspec import PortSpec, SchemeHandler, SharedPort

#: the id every new servo ships with (ROBOTIS and Feetech alike)
NEW_SERVO_ID = 1


class MockScheme(SchemeHandler):
    """The ``mock://`` handler."""

    bus_class = "servokin.sim.mockbus:MockBus"

    def parse(self, url: str, scheme: str | None) -> PortSpec:
        return PortSpec(url, scheme, simulated=True, in_memory=True, handler=self)

    def rest_options(self, spec: PortSpec, calibration, rest_ticks: Mapping[int, int],
                     bus_options: dict[str, Any], *, arm: Any = None) -> dict[str, Any]:
        if "sim_bus" in bus_options:          # the caller's own servos: where they are
            return bus_options
        for key, value in mock_bus_options(calibration, rest_ticks, spec.url, arm=arm).items():
            bus_options.setdefault(key, value)
        return bus_options

    def shared(self, spec: PortSpec, purpose: str, *, sim_buses: Mapping[str, Any] | None,
               name: str | None) -> SharedPort:
        # One in-memory bus per protocol, kept for as long as the opener lives; a protocol
        # without one gets an empty bus (nobody answers).
        from .bus import SimBus

        buses = dict(sim_buses or {})
        for protocol in tables.PROTOCOLS:
            buses.setdefault(protocol, SimBus(protocol, []))
        return SharedPort(spec.url, spec.url, {p: {"sim_bus": b} for p, b in buses.items()},
                          None, None)

    def simulated_bus(self, spec: PortSpec, bus) -> Any:
        return bus.sim

    def new_servo_bench(self, spec: PortSpec, calibration,
                        clock: Callable[[], float] | None) -> "NewServoBench":
        return NewServoBench(calibration, clock=clock or time.monotonic)

    def arm_at_rest(self, spec: PortSpec, calibration, rest_ticks: Mapping[int, int], *,
                    arm: Any = None) -> dict[str, Any]:
        from .bus import SimBus
        from .servo import offset_servo

        options = mock_bus_options(calibration, rest_ticks, spec.url, arm=arm)
        motion_class = motion_class_for(options.get("physics", False))
        offsets, registers = options.get("homing_offsets", {}), options.get("registers", {})
        servos = [offset_servo(j.spec, j.servo_id, baud=calibration.baud,
                               position=options["positions"][j.servo_id],
                               homing_offset=offsets.get(j.servo_id),
                               registers=registers.get(j.servo_id),
                               motion_class=motion_class)
                  for j in calibration.per_servo]
        if options.get("physics") and options.get("arm_load") is not None:
            options["arm_load"].attach(servos)
        return {calibration.protocol: SimBus(calibration.protocol, servos,
                                             host_baud=calibration.baud)}


def motion_class_for(physics: bool):
    """The motion model of a simulated servo with or without physics."""
    from .actuation import PhysicalMotion
    from .motion import IdealMotion

    return PhysicalMotion if physics else IdealMotion


def mock_bus_options(calibration, rest_ticks: Mapping[int, int],
                     url: str = "mock://", *, arm: Any = None) -> dict[str, Any]:
    """The :class:`~servokin.sim.mockbus.MockBus` options that simulate ``calibration``'s
    servos (bound to its arm) for the URL ``url``, carrying ``arm``'s weight.

    Parameters
    ----------
    calibration : Calibration
        Bound to the arm.
    rest_ticks : mapping of int to int
        Where each servo starts, ticks by id (the arm's rest pose).
    url : str
        A ``mock://`` URL; its ``object=``, ``physics=`` and ``payload=`` items are read here.
    arm : Arm, optional
        The arm, for its weight.

    Returns
    -------
    dict
        ``positions`` (ticks by id), ``homing_offsets`` where the calibration names them,
        ``registers`` of the joints' second servos (their Secondary_ID and Drive_Mode, as
        set up; they start where their joint's servo is), ``objects`` (ticks by id) when the
        URL places any, ``physics`` (whether the servos are physical) and ``arm_load`` (the
        arm's weight on them) when an arm is given.
    """
    positions = dict(rest_ticks)
    options: dict[str, Any] = {"positions": positions}
    offsets = {j.servo_id: j.homing_offset for j in calibration.joints
               if j.homing_offset is not None}
    if offsets:
        options["homing_offsets"] = offsets
    pairs = urllib.parse.parse_qsl(urllib.parse.urlsplit(str(url)).query,
                                   keep_blank_values=True)
    physics: bool | None = None
    payload: float | None = None
    for name, value in pairs:
        if name == "physics":
            physics = _url_flag(url, value)
            continue
        if name == "payload":
            payload = _url_payload(url, value)
            continue
        if name != "object":
            continue                     # the mock bus refuses it, naming what it takes
        objects = options.setdefault("objects", {})   # "object=" alone names none
        for part in filter(None, (p.strip() for p in value.split(","))):
            joint_name, _, number = part.rpartition(":")
            try:
                joint = calibration.joint(joint_name)
                ticks = joint.zero_tick + joint.direction * float(number) * joint.ticks_per_deg
            except (KeyError, ValueError):
                raise UsageError(f"port {url}: object={part} is not JOINT:VALUE with a joint "
                                 f"of the arm ({', '.join(calibration.joint_names)}) and a "
                                 "number") from None
            objects[joint.servo_id] = ticks
            positions[joint.servo_id] = joint.angle_to_ticks(joint.angle_range_deg[1]).ticks
    registers = start_registers(calibration)
    if registers:
        options["registers"] = registers
    for joint, second in calibration.secondaries:
        positions[second.servo_id] = positions[joint.servo_id]
    if arm is not None:
        from .armload import ArmLoad

        load = ArmLoad(arm, calibration, payload)
        options["arm_load"] = load
        options["physics"] = load.has_masses if physics is None else physics
    elif payload:
        raise UsageError(f"port {url}: payload= needs the arm whose tip carries it")
    elif physics is not None:
        options["physics"] = physics
    return options


def _url_flag(url: str, value: str) -> bool:
    text = value.strip().lower()
    if text in ("1", "true", "yes", "on"):
        return True
    if text in ("0", "false", "no", "off"):
        return False
    raise UsageError(f"port {url}: physics={value} is not 0 or 1")


def start_registers(calibration) -> dict[int, dict[str, int]]:
    """What the images of the servos hold, by id, once set up as the calibration was made (as
    the Homing_Offset it records): the Drive_Mode it records for a DYNAMIXEL X joint, and for
    each joint's second servo the joint's id in its Secondary_ID and bit 0 of its Drive_Mode
    as the calibration says."""
    registers: dict[int, dict[str, int]] = {}
    for joint in calibration.joints:
        if (joint.drive_mode is not None and "Drive_Mode" in joint.spec
                and joint.spec.family == "x"):
            registers[joint.servo_id] = {"Drive_Mode": int(joint.drive_mode)}
    for joint, second in calibration.secondaries:
        registers[second.servo_id] = {"Secondary_ID": joint.servo_id,
                                      "Drive_Mode": 1 if second.reverse else 0}
    return registers


def _url_payload(url: str, value: str) -> float:
    from .options import MAX_PAYLOAD_KG

    try:
        kg = float(value)
    except ValueError:
        kg = math.nan
    if not (math.isfinite(kg) and 0.0 <= kg <= MAX_PAYLOAD_KG):
        raise UsageError(f"port {url}: payload={value} is not a mass in kg (0 to "
                         f"{MAX_PAYLOAD_KG:g})")
    return kg


class NewServoBench:
    """A stand-in for a person with a box of new servos, for setup on ``mock://``.

    Each time a joint's servo is "connected", the previous servo is unplugged and a brand-new
    one of the joint's model is plugged in: id 1, the model's factory rate, resting a little
    off centre (two real servos never sit at the same tick). ``buses`` are the simulated buses
    (one per protocol) to give :func:`servokin.workflows.probe.opener_for`.
    """

    def __init__(self, calibration, *, clock: Callable[[], float] = time.monotonic) -> None:
        from .bus import SimBus

        self.protocol = calibration.protocol
        self.buses = {self.protocol: SimBus(self.protocol, [])}
        self.clock = clock
        self._joint: str | None = None
        self.plugged = 0

    @property
    def bus(self):
        return self.buses[self.protocol]

    def connect(self, target) -> None:
        """Plug in a new servo for ``target`` (a setup target: ``joint``, ``spec``)."""
        from .servo import SimServo

        if target.joint == self._joint:
            return   # asked again for the same joint: the same servo is still plugged in
        self._joint = target.joint
        for servo in list(self.bus.servos):
            self.bus.remove(servo)
        self.plugged += 1
        position = target.spec.center_tick + 37 * self.plugged
        self.bus.add(SimServo(target.spec, NEW_SERVO_ID, baud=None, position=position,
                              clock=self.clock))


#: the handler the port layer finds for ``mock://``
HANDLER = MockScheme()
