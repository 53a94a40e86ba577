"""The emergency stop: every servo of the arm limp now, even while another servokin process
holds the port.

:func:`emergency_stop` opens the port. When another servokin holds it (``play --loop``,
``jog``, ``mirror``...: its pid is the one the port's lock names), that process is asked to
turn the torque off at once and exit (:data:`~servokin.controller.signals.ESTOP_SIGNAL`); it
acknowledges within :data:`ACK_WITHIN_S` (:func:`~servokin.controller.signals.acknowledge`),
else it is killed (a frozen program must not keep the arm). Once the port is free, this
process turns the torque off on every servo whose model answers as the calibration says
(Torque_Enable is not at the same address on every model), and reads it back. A port held by
a program that is not servokin is not touched: it is named, and the power switch is what
stops the arm then.

Nothing here replaces a power switch within reach: a servo that no longer answers (a cable
pulled, a firmware fault) is stopped by its power only.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass, field
from typing import Callable

from ..buses.factory import open_bus
from ..buses.interface import Bus
from ..buses.ports import local_device, lock_holder
from ..calibration import Calibration
from ..controller.signals import ESTOP_SIGNAL, ack_path
from ..errors import CommunicationError, PortBusyError, ServokinError

#: how long the holder has to acknowledge before it is killed, seconds
ACK_WITHIN_S = 0.5
#: how long after the request every servo must be limp, seconds: the port must be free by
#: then, less the time the torque-off itself takes
LIMP_WITHIN_S = 2.0
POLL_S = 0.01
#: what this process keeps for its own torque-off of every servo, seconds: a holder that
#: acknowledged and still holds the port this close to LIMP_WITHIN_S is killed
OWN_STOP_S = 0.4


@dataclass
class StopReport:
    """What an e-stop did.

    ``holder``: (pid, command line) of the servokin process that held the port, or None;
    ``acknowledged_s``: when it acknowledged, seconds after the request (None: it did not,
    and ``killed`` says it was killed); ``limp``: the servos read back with torque off;
    ``still_on``: those read back with torque on; ``silent``: those that did not answer (or
    are another model: their torque was not touched); ``limp_s``: seconds from the request
    until every servo that answers read back limp."""

    holder: tuple[int, str] | None = None
    acknowledged_s: float | None = None
    killed: bool = False
    limp: list[int] = field(default_factory=list)
    still_on: list[int] = field(default_factory=list)
    silent: list[int] = field(default_factory=list)
    limp_s: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.still_on and not self.silent


def _is_servokin(command: str) -> bool:
    return "servokin" in command


def emergency_stop(port: str, calibration: Calibration, *,
                   open_port: Callable[[], Bus] | None = None,
                   clock: Callable[[], float] = time.monotonic,
                   sleep: Callable[[float], object] = time.sleep) -> StopReport:
    """Every servo of ``calibration`` on ``port`` limp now (see the module docstring).

    Parameters
    ----------
    port : str
        The port the arm is on (a device path or a URL).
    calibration : Calibration
        Which servos: ids, models, protocol and rate.
    open_port : callable, optional
        How the bus is opened (default: the calibration's bus on ``port``).
    clock, sleep : callable
        Seconds, and how to wait.

    Returns
    -------
    StopReport

    Raises
    ------
    PortBusyError
        The port is held by a program that is not servokin (named), or stays held.
    """
    opener = open_port or (lambda: open_bus(port, calibration.protocol, baud=calibration.baud,
                                            models={j.servo_id: j.model
                                                    for j in calibration.joints}))
    asked = clock()
    report = StopReport()
    try:
        bus = opener()
    except PortBusyError as busy:
        bus = _take_over(port, busy, opener, report, asked, clock, sleep)
    try:
        _torque_off(bus, calibration, report)
    finally:
        bus.close()
    report.limp_s = clock() - asked
    return report


def _take_over(port: str, busy: PortBusyError, opener, report: StopReport, asked: float,
               clock, sleep) -> Bus:
    """Ask the servokin that holds ``port`` to stop, kill it if it does not answer, and
    return the bus once the port is free."""
    device = local_device(port)
    holder = lock_holder(device) if device else None
    if holder is None or not _is_servokin(holder[1]) or holder[0] == os.getpid():
        raise PortBusyError(
            f"{busy.message}: it is not a servokin process this one can stop",
            port=busy.port, owner=busy.owner,
            hint="stop that program by its own means, or switch the servos' power off")
    pid = holder[0]
    report.holder = holder
    ack = ack_path(pid)
    try:
        ack.unlink()
    except OSError:
        pass
    try:
        os.kill(pid, getattr(signal, ESTOP_SIGNAL))
    except ProcessLookupError:
        pass                                   # it ended meanwhile: the port frees itself
    while clock() - asked < ACK_WITHIN_S:
        if ack.exists():
            report.acknowledged_s = clock() - asked
            break
        sleep(POLL_S)
    if report.acknowledged_s is None:
        report.killed = _kill(pid)
    try:
        ack.unlink()
    except OSError:
        pass
    last: PortBusyError = busy
    while clock() - asked < LIMP_WITHIN_S:
        try:
            return opener()
        except PortBusyError as still:
            last = still
            if not report.killed and clock() - asked >= LIMP_WITHIN_S - OWN_STOP_S:
                report.killed = _kill(pid)       # acknowledged, and hangs in its clean-up
            sleep(POLL_S)
    raise PortBusyError(f"{last.message}, {LIMP_WITHIN_S:g} s after the emergency stop was "
                        "asked", port=last.port, owner=last.owner,
                        hint="switch the servos' power off")


def _kill(pid: int) -> bool:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        return False
    return True


def _torque_off(bus: Bus, calibration: Calibration, report: StopReport) -> None:
    """Torque off on every servo of the calibration's model, read back; the others named."""
    mine = []
    for joint in calibration.joints:
        try:
            info = bus.ping(joint.servo_id)
        except CommunicationError:
            info = None
        if info is None or info.model_number != joint.spec.model_number:
            report.silent.append(joint.servo_id)
            continue
        bus.set_model(joint.servo_id, joint.spec)
        mine.append(joint.servo_id)
    for servo_id in mine:
        try:
            bus.write(servo_id, "Torque_Enable", 0)
            off = bus.read(servo_id, "Torque_Enable") == 0
        except ServokinError:
            off = False
        (report.limp if off else report.still_on).append(servo_id)
