"""``servokin sim-port``: a simulated servo bus on a pseudo-terminal.

Prints the device path as the first line of standard output, then serves until SIGINT,
SIGTERM or SIGHUP and exits with 0; what it serves and, at the end, the fault counters go to
standard error. Every ``sim://`` URL option has a flag of the same name and default
(:mod:`servokin.sim.options`); the values are checked by the same code. ``--link PATH`` makes
a symbolic link to the pty and ``--control SOCKET`` serves the control socket of
:mod:`servokin.sim.control`; both are removed at exit.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from .. import servos
from ..errors import PortError, UsageError
from ..resources import DEFAULT_ARM
from . import add_command

DESCRIPTION = """\
Serve simulated servos on a pseudo-terminal. Any program opens the printed device path like
a real USB adapter: the unmodified dynamixel-sdk or scservo_sdk, servokin --port PATH, a
terminal program. Prints the path as the first line, serves until Ctrl-C (SIGINT), SIGTERM
or SIGHUP.

Defaults: ids 1,2,3; models XL430-W250 (dxl2), AX-12A (dxl1), STS3215 (feetech); servos at
1000000 bps ('--baud factory': each model's factory rate), each at its centre tick. Given
--calibration (or --arm: its shipped calibration), the servos are the calibration's (ids,
models, baud, unless --ids, --model or --baud say otherwise; a joint's second servo set up
to follow it) and start at the arm's rest pose, as on mock://, and carry its weight: with
--physics (the default when the arm has masses) each servo runs as its firmware does
(position loop, motor, friction, backlash, heating, overload protection), the arm's gravity
and --payload KG at its tip pulling on it; --no-physics gives ideal servos. Replies take the
time they take on a real bus: the request's bytes at the baud rate the client set (10 bits a
byte), the servo's Return Delay Time (500 us on a new X-series or AX servo), the reply's
bytes; '--wire-timing 0' answers at once. Faults are seeded with --seed (otherwise a random
seed, printed) and counted; the counts are printed at exit.

--link PATH makes PATH a symbolic link to the pty (tools that list /dev/tty* then see it);
--control SOCKET takes requests from other programs, one JSON object a line, each answered
with one: {"op": "move", "id": N, "ticks": T} turns a torque-off shaft by hand, {"op":
"sweep", "id": N, "from": A, "to": B, "seconds": S} turns it from A to B, {"op": "unplug",
"id": N} and {"op": "plug", "id": N} take a servo off the bus and put it (or a new one, at
factory defaults) on, {"op": "power_cycle"} powers every servo off and on, {"op": "state",
"id": N} tells what it holds. Answers are {"ok": true, ...} or {"ok": false, "error": "..."}.
Both are removed at exit."""

EXAMPLE = """\
servokin sim-port --protocol dxl2
servokin sim-port --protocol feetech --ids 1,2,3,4,5,6 --drop 0.02 --seed 7
servokin sim-port --protocol dxl2 --ids 1,1,1 --baud factory     # three new servos
servokin sim-port --protocol dxl2 --wire-timing 0                # answer at once
servokin sim-port --protocol feetech --ids 1,2,3,4,5,6 --link /dev/ttySIM0 --control /tmp/arm.sock"""


#: (flag, sim:// option, metavar, help) of every option that takes a value, by group; a new
#: sim:// option (the physics of the arm, say) gets its flag by a row here
BUS_FLAGS = (
    ("--ids", "ids", "1,2,3", "servo ids, repeats allowed (1,1,1: new servos colliding); "
                              "default 1,2,3"),
    ("--model", "model", "NAME", None),                   # help built from the model list
    ("--baud", "baud", "B", "the servos' baud rate, or one per id, or 'factory'; "
                            "default 1000000"),
    ("--voltage", "voltage", "V", "input voltage, 0 to 25.5 V, for all (7.0) or per id "
                                  "(2:6.0,3:12.1)"),
    ("--temperature", "temperature", "C", "temperature, 0 to 150 degrees C, for all or per id "
                                          "(2:80)"),
    ("--position", "position", "TICKS", "present position at power-on in ticks, for all or one "
                                        "per id in the order of --ids (2048,2100); default the "
                                        "centre tick, or the arm's rest pose with --arm"),
    ("--homing-offset", "homing-offset", "N", "the servos' Homing_Offset register, for all or "
                                              "per id (2:-1200), as a LeRobot calibration "
                                              "leaves it; --position is then what they read"),
    ("--object", "object", "ID:TICK", "an object the servo's shaft cannot pass at that "
                                      "present position (what a gripper closes on), per id "
                                      "(6:2500,...)"),
    ("--secondary-id", "secondary-id", "ID:N", "the servo's Secondary_ID register, per id "
                                               "(3:2: servo 3 follows id 2, as a joint's "
                                               "second servo; default 255, off)"),
    ("--drive-mode", "drive-mode", "ID:VALUE", "the servo's Drive_Mode register, per id (3:1: "
                                               "Reverse mode); --position is what it reads"),
    ("--latency-ms", "latency-ms", "N", "every reply N ms after its request, like a USB "
                                        "adapter's latency timer (16 emulates an FTDI "
                                        "default); default 0"),
    ("--wire-timing", "wire-timing", "0|1", "1: replies no earlier than on a real bus (bytes at "
                                            "the baud rate, the servos' Return Delay Time); 0: "
                                            "at once; default 1"),
    # a switch (metavar None): --physics / --no-physics
    ("--physics", "physics", None, "servos as their firmware runs them, carrying the arm's "
                                   "weight (position loop, motor, friction, backlash, "
                                   "heating, protections), or ideal; default: physics when "
                                   "the arm has masses"),
    ("--payload", "payload", "KG", "a mass at the arm's default tip, kg (needs --arm); "
                                   "default the arm file's payload_kg"),
)
FAULT_FLAGS = (
    ("--drop", "drop", "P", "drop a reply with probability P"),
    ("--corrupt", "corrupt", "P", "change one byte of a reply with probability P"),
    ("--late", "late", "P", "deliver a reply late with probability P"),
    ("--late-ms", "late-ms", "N", "how late a late reply is, in ms; default 50"),
    ("--unplug-after", "unplug-after", "N", "the adapter vanishes after N transactions"),
    ("--seed", "seed", "S", "seed of the fault generator"),
)
#: the sim:// options that are not a flag with a value: protocol (required), echo (a switch),
#: hw-error (repeatable), arm (sim-port is given the arm file itself: --arm)
OTHER_OPTIONS = ("protocol", "echo", "hw-error", "arm")


def _dest(flag: str) -> str:
    return flag[2:].replace("-", "_")


def register(subparsers, common) -> None:
    parser = add_command(subparsers, common, "sim-port", help="serve simulated servos on a pty",
                         description=DESCRIPTION, example=EXAMPLE)
    bus = parser.add_argument_group("the simulated bus")
    bus.add_argument("--protocol", required=True, choices=("dxl2", "dxl1", "feetech"),
                     help="the protocol the servos speak")
    models_help = ("servo model, or one per id separated by commas: "
                   + "; ".join(f"{protocol}: " + ", ".join(
                       spec.name for spec in servos.models_for(protocol))
                       for protocol in servos.PROTOCOLS))
    for flag, _, metavar, text in BUS_FLAGS:
        if metavar is None:
            bus.add_argument(flag, action=argparse.BooleanOptionalAction, default=None,
                             help=text)
        else:
            bus.add_argument(flag, metavar=metavar, default=None, help=text or models_help)
    faults = parser.add_argument_group("faults (seeded, counted)")
    for flag, _, metavar, text in FAULT_FLAGS:
        faults.add_argument(flag, metavar=metavar, default=None, help=text)
    faults.add_argument("--echo", action="store_true",
                        help="echo every instruction (a half-duplex adapter without "
                             "echo cancellation)")
    faults.add_argument("--hw-error", metavar="ID:KIND[@N]", action="append", default=None,
                        help="latch a hardware fault (overload, overheating, voltage, ...) in "
                             "servo ID, from the start or after N transactions; repeatable")
    reach = parser.add_argument_group("reaching the port")
    reach.add_argument("--link", metavar="PATH", default=None,
                       help="also make PATH a symbolic link to the pty (e.g. /dev/ttySIM0, for "
                            "tools that list /dev/tty*); removed at exit")
    reach.add_argument("--control", metavar="SOCKET", default=None,
                       help="serve a control socket at SOCKET: one JSON request a line (move, "
                            "sweep, unplug, plug, power_cycle, state), one JSON answer a line")
    parser.set_defaults(run=run)


_FLAG_TO_OPTION = {_dest(flag): option for flag, option, _, _ in BUS_FLAGS + FAULT_FLAGS}


def options_from_args(args):
    """The :class:`~servokin.sim.options.SimOptions` the flags describe."""
    from ..sim.options import OPTION_NAMES, OptionError, from_pairs

    pairs = {"protocol": args.protocol}
    for attribute, option in _FLAG_TO_OPTION.items():
        value = getattr(args, attribute, None)
        if isinstance(value, bool):
            pairs[option] = "1" if value else "0"
        elif value is not None:
            pairs[option] = value
    if args.echo:
        pairs["echo"] = "1"
    if args.hw_error:
        pairs["hw-error"] = ",".join(args.hw_error)
    try:
        return from_pairs(pairs, protocol_default=None)
    except OptionError as error:
        message = str(error)
        if message.split(":", 1)[0] in OPTION_NAMES:
            message = "--" + message            # "ids: ..." -> "--ids: ..."
        raise UsageError(message) from None


def _from_arm(args):
    """With --calibration or --arm: the calibration's servos (where no flag says otherwise),
    at the arm's rest pose (the rule of mock://: simulated servos start where the arm rests,
    wherever servokin knows the arm); returns (arm, calibration), or None without them."""
    if args.calibration is None and args.arm == DEFAULT_ARM:
        return None
    from ..controller import rest_ticks
    from .session import load_arm_and_calibration

    arm, calibration = load_arm_and_calibration(args)
    if calibration.protocol != args.protocol:
        raise UsageError(f"--protocol {args.protocol}, but the calibration's servos speak "
                         f"{calibration.protocol}")
    if args.ids is not None:
        return arm, calibration          # other servos than the calibration's: centre ticks
    servos = calibration.per_servo               # a joint's second servo too
    args.ids = ",".join(str(j.servo_id) for j in servos)
    if args.model is None:
        args.model = ",".join(j.model for j in servos)
    if args.baud is None:
        args.baud = str(calibration.baud)
    if args.position is None:
        ticks = rest_ticks(arm, calibration)
        for joint, second in calibration.secondaries:       # where its joint's servo is
            ticks[second.servo_id] = ticks[joint.servo_id]
        args.position = ",".join(str(ticks[j.servo_id]) for j in servos)
    from ..sim.port_mock import start_registers

    registers = start_registers(calibration)       # as the calibration was made
    followers = [(i, r["Secondary_ID"]) for i, r in registers.items() if "Secondary_ID" in r]
    if followers and args.secondary_id is None:
        args.secondary_id = ",".join(f"{i}:{n}" for i, n in followers)
    modes = [(i, r["Drive_Mode"]) for i, r in registers.items() if "Drive_Mode" in r]
    if modes and args.drive_mode is None:
        args.drive_mode = ",".join(f"{i}:{m}" for i, m in modes)
    return arm, calibration


class _Link:
    """``--link PATH``: a symbolic link to the pty, removed again at exit. A link left by a
    sim-port that was killed is replaced; anything else at PATH is an error."""

    def __init__(self, path: str | None, target: str) -> None:
        self.path = path
        if path is None:
            return
        if os.path.islink(path):
            os.unlink(path)
        elif os.path.lexists(path):
            raise UsageError(f"--link {path}: that path exists and is not a symbolic link; "
                             "choose another path")
        try:
            os.symlink(target, path)
        except OSError as error:
            raise UsageError(f"--link {path}: cannot make the link ({error.strerror}); "
                             "choose a path you may write to") from None

    def remove(self) -> None:
        if self.path is not None and os.path.islink(self.path):
            os.unlink(self.path)


def _hand_models(options) -> dict[int, str]:
    """The model of a new servo plugged in at each id the options name."""
    return {servo_id: options.spec_for(i).name for i, servo_id in enumerate(options.ids)}


def run(args) -> int:
    if not sys.platform.startswith(("linux", "darwin", "freebsd")):
        raise PortError("sim-port needs pseudo-terminals (Linux, macOS); "
                        "use a sim:// URL instead", port="pty")
    known = _from_arm(args)
    options = options_from_args(args)

    from ..sim.armload import ArmLoad
    from ..sim.control import ControlServer
    from ..sim.hand import SimHand
    from ..sim.options import OptionError, build_bus
    from ..sim.ptybridge import PtyBridge

    arm_load = None if known is None else ArmLoad(known[0], known[1], options.payload_kg)
    # a pty stands in for a real adapter: real timing unless asked otherwise
    try:
        bus = build_bus(options, wire_timing=True, arm_load=arm_load)
    except OptionError as error:
        raise UsageError("--" + str(error)) from None
    stop = []

    def on_signal(signum, frame):
        stop.append(signum)

    previous = {sig: signal.signal(sig, on_signal)
                for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    control = None
    link = _Link(None, "")
    try:
        with PtyBridge(bus) as bridge:
            link = _Link(args.link, bridge.path)
            if args.control is not None:
                hand = SimHand(bus, models=_hand_models(options), lock=bridge.lock)
                try:
                    control = ControlServer(args.control, hand)
                except OSError as error:
                    raise UsageError(f"--control {args.control}: {error}") from None
            print(bridge.path, flush=True)
            timing = "wire timing" if bus.wire_timing else "no wire timing"
            reach = "".join([f", linked as {args.link}" if args.link else "",
                             f", control socket {args.control}" if control else ""])
            physical = any(hasattr(servo.motion, "profile") for servo in bus.servos)
            if physical:
                weight = (f" carrying {known[0].name}" if known is not None and
                          arm_load is not None and arm_load.has_masses else "")
                timing += f"; servos as their firmware runs them{weight}"
            print(f"servokin sim-port: {options.describe()}; {timing}; fault seed "
                  f"{bus.faults.seed}; serving {bridge.path}{reach} until Ctrl-C",
                  file=sys.stderr, flush=True)
            was_plugged = True
            while not stop:
                bridge.serve_once(0.02 if control else 0.05)
                if control is not None:
                    control.serve_pending()
                if was_plugged and bus.unplugged:
                    was_plugged = False
                    print(f"servokin sim-port: unplugged after {bus.transactions} "
                          f"transactions ({bridge.path} is gone)", file=sys.stderr, flush=True)
            bridge.drain()              # what came before the signal is counted
    finally:
        if control is not None:
            control.close()
        link.remove()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    counts = bus.counts
    faults = ", ".join(f"{name} {counts[name]}" for name in
                       ("drop", "corrupt", "late", "echo", "hw-error", "unplug", "collision"))
    print(f"servokin sim-port: stopped; {counts['transactions']} transactions; "
          f"injected: {faults}", file=sys.stderr, flush=True)
    return 0
