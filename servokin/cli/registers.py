"""One servo by its control table: ``read``, ``write``, ``table``, ``reboot``, ``reset``.

The work is in :mod:`servokin.workflows.registers`; these commands open the calibration's bus
(protocol and baud rate), find the model of the servo at the id (the calibration's, or what
its ping says) and print what the servo holds.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import NoReplyError, UsageError
from . import add_command
from .output import emit_json, shown, table
from .session import is_mock, load_arm_and_calibration, open_plain_bus

_MOCK_NOTE = "; on mock:// nothing is kept after this run"


def _servo_id(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a servo id (a whole number)") from None
    if not 0 <= value <= 253:
        raise argparse.ArgumentTypeError(f"servo ids run from 0 to 253, not {value}")
    return value


def _value(text: str) -> int:
    try:
        return int(text.strip(), 0)          # 0x1F as well as 31
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number (the value the "
                                         "register stores)") from None


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "read", help="read one control-table item of a servo",
        description="Read one item of the control table of the servo at ID, by its name "
                    "(as `servokin table ID` lists them; case does not matter): the value "
                    "the servo stores and, for items with a unit, the value in it.",
        example="servokin read 1 Present_Temperature\n"
                "servokin --port /dev/ttyUSB0 read 3 return_delay_time --json")
    p.add_argument("id", type=_servo_id, metavar="ID")
    p.add_argument("register", metavar="REGISTER")
    p.set_defaults(run=run_read)

    p = add_command(
        subparsers, common, "write", help="write one control-table item of a servo",
        description="Write VALUE (the integer the register stores; `servokin table ID` shows "
                    "the units) to one item of the servo at ID, then read it back. Refused "
                    "before anything is sent: read-only items, values out of the item's "
                    "range, EEPROM items while the torque is on (`servokin torque off` "
                    "first), goals (use `servokin joints`, which keeps them in the calibrated "
                    "range) and ID or baud rate (use `servokin setup`). Refused unless "
                    "--force, saying what they would do: items that change what a tick means "
                    "or how the servo answers (Homing_Offset, Drive_Mode, Operating_Mode, "
                    "the position limits, Protocol_Type, Torque_Enable other than 0 or 1, "
                    "Status_Return_Level below what servokin needs). A Homing_Offset (or a "
                    "Feetech Torque_Enable 128, which re-zeroes the servo) is written with "
                    "--save-calibration FILE: the calibration shifted to match, so that "
                    "every angle stays where it was.",
        example="servokin torque off\nservokin write 1 Return_Delay_Time 0\n"
                "servokin write 2 Position_P_Gain 640\n"
                "servokin write 1 Homing_Offset 100 --save-calibration my-arm.toml")
    p.add_argument("id", type=_servo_id, metavar="ID")
    p.add_argument("register", metavar="REGISTER")
    p.add_argument("value", type=_value, metavar="VALUE")
    p.add_argument("--force", action="store_true",
                   help="write an item that changes what a tick means or how the servo "
                        "answers anyway (the calibration may no longer fit: calibrate again)")
    p.add_argument("--save-calibration", metavar="FILE", default=None,
                   help="with a Homing_Offset: write it, and save the calibration shifted "
                        "by what every position moved to FILE (use that file from then on)")
    p.set_defaults(run=run_write)

    p = add_command(
        subparsers, common, "table", help="the whole control table of a servo, decoded",
        description="Read every item of the control table of the servo at ID: address, size, "
                    "access, EEPROM or RAM, the stored value and the value in its unit.",
        example="servokin table 1\nservokin --port /dev/ttyUSB0 table 2 --json")
    p.add_argument("id", type=_servo_id, metavar="ID")
    p.set_defaults(run=run_table)

    p = add_command(
        subparsers, common, "reboot", help="reboot a servo (clears a latched hardware error)",
        description="Reboot the servo at ID, as a power cycle would: a latched hardware error "
                    "(overload, overheating) clears and its torque goes off (support the arm). "
                    "Protocol 1.0 servos have no reboot: power-cycle them.",
        example="servokin reboot 2")
    p.add_argument("id", type=_servo_id, metavar="ID")
    p.set_defaults(run=run_reboot)

    p = add_command(
        subparsers, common, "reset", help="factory reset of a servo (asks first)",
        description="Reset the EEPROM of the servo at ID to its factory values (limits, "
                    "gains, return delay, operating mode...), keeping its ID and baud rate "
                    "unless --all. Asks for a yes first (or --yes). The servo reboots, torque "
                    "off. Protocol 1.0 servos always reset their ID and rate too (give --all); "
                    "Feetech servos have no reset instruction.",
        example="servokin reset 3\nservokin reset 1 --all --yes   # back to id 1, factory rate")
    p.add_argument("id", type=_servo_id, metavar="ID")
    p.add_argument("--all", action="store_true",
                   help="reset the ID and baud rate too (the servo then answers at its "
                        "factory id and rate)")
    p.add_argument("--yes", "-y", action="store_true", help="do not ask")
    p.set_defaults(run=run_reset)


def _open(args):
    """The bus, with the model of the servo at ``args.id`` known (the calibration's, or the
    one its ping reports)."""
    arm, calibration = load_arm_and_calibration(args)
    bus = open_plain_bus(args, calibration.protocol, calibration.baud, calibration, arm)
    try:
        info = bus.ping(args.id)
        if info is None:
            raise NoReplyError(servo_id=args.id, port=args.port, instruction="ping",
                               cause="no reply",
                               hint=f"is it at id {args.id}, {calibration.baud} bps "
                                    f"({calibration.protocol})? `servokin scan --baud all "
                                    "--protocol all` finds it")
        if info.model is None:
            raise UsageError(f"servo {args.id} is an unknown model (number "
                             f"{info.model_number}): its control table is not known")
        bus.set_model(args.id, info.model)
    except BaseException:
        bus.close()
        raise
    return bus


def _named(call, args):
    """``call()``, with a pointer to the list of names when the register is unknown."""
    from ..workflows.registers import UnknownRegister

    try:
        return call()
    except UnknownRegister as error:
        raise UsageError(error.message, hint=f"`servokin table {args.id}` lists every "
                                             "register with its value") from None


def run_read(args) -> int:
    from ..workflows import registers

    bus = _open(args)
    try:
        reading = _named(lambda: registers.read(bus, args.id, args.register), args)
    finally:
        bus.close()
    if args.json:
        emit_json(reading.to_json())
    else:
        print(f"servo {args.id} {reading.register.name} = {reading.words}")
    return 0


def _protected(args, refusal) -> UsageError:
    """A refused write in the command line's words: what would happen, and the flags."""
    how = ("give --save-calibration FILE to write it and save the calibration shifted to "
           "match, or --force to write it anyway" if refusal.shifts
           else "give --force to write it anyway (then calibrate again)")
    return UsageError(refusal.message, hint=how)


def run_write(args) -> int:
    from ..calibration import save_calibration
    from ..workflows import registers

    arm, calibration = load_arm_and_calibration(args)
    bus = _open(args)
    try:
        spec = bus.spec(args.id)
        reg = _named(lambda: registers.find_register(spec, args.register), args)
        registers.check_write(spec, reg, args.value)
        refusal = registers.protection(spec, reg, args.value)
        saving = args.save_calibration is not None
        if saving and (refusal is None or not refusal.shifts):
            raise UsageError(f"--save-calibration goes with an item that shifts every "
                             f"position (Homing_Offset), not {reg.name} = {args.value}",
                             hint="give --force to write it anyway" if refusal else
                                  "leave --save-calibration out")
        if refusal is not None and not (args.force or saving):
            raise _protected(args, refusal)
        written = registers.write(bus, args.id, reg.name, args.value, force=True)
        offset = (bus.read(args.id, "Homing_Offset") if saving and "Homing_Offset" in spec
                  else None)
    finally:
        bus.close()
    before, after = written.before, written.after
    saved = None
    if saving:
        shifted = registers.shifted_calibration(calibration, args.id, written.shift_ticks,
                                                offset)
        saved = save_calibration(shifted, args.save_calibration, comment=(
            f"The calibration {calibration.path or ''} shifted by {written.shift_ticks} ticks "
            f"for servo {args.id}, written by `servokin write {args.id} {reg.name} "
            f"{args.value}`:\nevery angle means what it meant before the write."))
    if args.json:
        emit_json({**after.to_json(), "before": before.value, "written": args.value,
                   "shift_ticks": written.shift_ticks,
                   "calibration_saved": None if saved is None else str(saved)})
    else:
        print(f"servo {args.id} {after.register.name}: {before.words} -> {after.words}"
              + (" (EEPROM: kept over power-off)" if after.eeprom else " (RAM: lost at "
                 "power-off)") + (_MOCK_NOTE if is_mock(args.port) else ""))
        if saved is not None:
            print(f"its positions moved by {written.shift_ticks} ticks; saved {saved}, the "
                  f"calibration shifted to match: use it from now on (--calibration {saved})")
        elif refusal is not None:
            print(f"servokin: warning: written with --force: {refusal.consequence}"
                  + (f" (its positions moved by {written.shift_ticks} ticks)"
                     if written.shift_ticks else "") + "; calibrate again before moving it",
                  file=sys.stderr)
    if after.value != args.value:
        print(f"servokin: error: servo {args.id} holds {after.value}, not the {args.value} "
              "written", file=sys.stderr)
        return 3
    return 0


def run_table(args) -> int:
    from ..workflows import registers

    bus = _open(args)
    try:
        model = bus.spec(args.id).name
        readings = registers.table(bus, args.id)
    finally:
        bus.close()
    if args.json:
        emit_json({"id": args.id, "model": model, "port": args.port,
                   "registers": [r.to_json() for r in readings]})
        return 0
    from .output import console

    t = table("address>", "name", "size>", "access", "area", "value>", "in units>",
              "accepts", title=f"servo {args.id}: {model} on {shown(args.port)}")
    t.columns[1].no_wrap = True
    for r in readings:
        reg = r.register
        t.add_row(str(reg.address), reg.name, str(reg.size), reg.access,
                  "EEPROM" if r.eeprom else "RAM", str(r.value),
                  f"{r.physical:g} {reg.unit}" if reg.unit else "",
                  registers.accepted(reg) if reg.writable else "")
    console().print(t)
    return 0


def run_reboot(args) -> int:
    bus = _open(args)
    try:
        bus.reboot(args.id)
    finally:
        bus.close()
    if args.json:
        emit_json({"id": args.id, "rebooted": True, "torque": "off"})
    else:
        print(f"servo {args.id} rebooted: its torque is off and a latched hardware error is "
              "cleared")
    return 0


def run_reset(args) -> int:
    from .hardware import ask_yes_no

    bus = _open(args)
    try:
        model = bus.spec(args.id).name
        if not bus.can_factory_reset:
            raise UsageError(f"a {model} on {bus.protocol} has no factory reset servokin can "
                             "send", hint="use the vendor's tool (FD for Feetech)")
        kept = "" if args.all else " (keeping its ID and baud rate)"
        if not args.yes and not ask_yes_no(f"Reset servo {args.id} ({model}) to its factory "
                                           f"settings{kept}?"):
            raise UsageError(f"servo {args.id} was not reset (no yes)",
                             hint="answer y, or add --yes")
        bus.factory_reset(args.id, keep_id=not args.all, keep_baud=not args.all)
    finally:
        bus.close()
    if args.json:
        emit_json({"id": args.id, "reset": True, "kept": [] if args.all else ["ID",
                                                                              "Baud_Rate"]})
    else:
        print(f"servo {args.id} ({model}) reset to its factory settings{kept}; it rebooted "
              "with its torque off"
              + ("; it now answers at its factory id and rate (`servokin scan --baud all`)"
                 if args.all else ""))
    return 0
