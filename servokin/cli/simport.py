"""``servokin sim-port``: a simulated servo bus on a pseudo-terminal.

Prints the device path as the first line of standard output, then serves until SIGINT or
SIGTERM and exits with 0; what it serves and, at the end, the fault counters go to standard
error. Options have the names and defaults of the ``sim://`` URL options
(:mod:`servokin.sim.protocol_sim`); the values are checked by the same code.
"""

from __future__ import annotations

import signal
import sys

from .. import servos
from ..errors import PortError, UsageError
from ..resources import DEFAULT_ARM
from . import add_command

DESCRIPTION = """\
Serve simulated servos on a pseudo-terminal. Any program opens the printed device path like
a real USB adapter: the unmodified dynamixel-sdk or scservo_sdk, servokin --port PATH, a
terminal program. Prints the path as the first line, serves until Ctrl-C (SIGINT) or SIGTERM.

Defaults: ids 1,2,3; models XL430-W250 (dxl2), AX-12A (dxl1), STS3215 (feetech); servos at
1000000 bps ('--baud factory': each model's factory rate), each at its centre tick. Given
--calibration (or --arm: its shipped calibration), the servos are the calibration's (ids,
models, baud, unless --ids, --model or --baud say otherwise) and start at the arm's rest
pose, as on mock://. Replies take the time they take on a real bus: the request's bytes at
the baud rate the client set (10 bits a byte), the servo's Return Delay Time (500 us on a new
X-series or AX servo), the reply's bytes; '--wire-timing 0' answers at once. Faults are
seeded with --seed (otherwise a random seed, printed) and
counted; the counts are printed at exit."""

EXAMPLE = """\
servokin sim-port --protocol dxl2
servokin sim-port --protocol feetech --ids 1,2,3,4,5,6 --drop 0.02 --seed 7
servokin sim-port --protocol dxl2 --ids 1,1,1 --baud factory     # three new servos
servokin sim-port --protocol dxl2 --wire-timing 0                # answer at once"""


def register(subparsers, common) -> None:
    parser = add_command(subparsers, common, "sim-port", help="serve simulated servos on a pty",
                         description=DESCRIPTION, example=EXAMPLE)
    bus = parser.add_argument_group("the simulated bus")
    bus.add_argument("--protocol", required=True, choices=("dxl2", "dxl1", "feetech"),
                     help="the protocol the servos speak")
    bus.add_argument("--ids", metavar="1,2,3", default=None,
                     help="servo ids, repeats allowed (1,1,1: new servos colliding); "
                          "default 1,2,3")
    bus.add_argument("--model", metavar="NAME", default=None,
                     help="servo model, or one per id separated by commas: "
                          + "; ".join(f"{protocol}: " + ", ".join(
                              spec.name for spec in servos.models_for(protocol))
                              for protocol in servos.PROTOCOLS))
    bus.add_argument("--baud", metavar="B", default=None,
                     help="the servos' baud rate, or one per id, or 'factory'; "
                          "default 1000000")
    bus.add_argument("--voltage", metavar="V", default=None,
                     help="input voltage, 0 to 25.5 V, for all (7.0) or per id (2:6.0,3:12.1)")
    bus.add_argument("--temperature", metavar="C", default=None,
                     help="temperature, 0 to 150 degrees C, for all or per id (2:80)")
    bus.add_argument("--latency-ms", metavar="N", default=None,
                     help="every reply N ms after its request, like a USB adapter's latency "
                          "timer (16 emulates an FTDI default); default 0")
    bus.add_argument("--wire-timing", metavar="0|1", default=None,
                     help="1: replies no earlier than on a real bus (bytes at the baud rate, "
                          "the servos' Return Delay Time); 0: at once; default 1")
    faults = parser.add_argument_group("faults (seeded, counted)")
    faults.add_argument("--drop", metavar="P", default=None,
                        help="drop a reply with probability P")
    faults.add_argument("--corrupt", metavar="P", default=None,
                        help="change one byte of a reply with probability P")
    faults.add_argument("--late", metavar="P", default=None,
                        help="deliver a reply late with probability P")
    faults.add_argument("--late-ms", metavar="N", default=None,
                        help="how late a late reply is, in ms; default 50")
    faults.add_argument("--unplug-after", metavar="N", default=None,
                        help="the adapter vanishes after N transactions")
    faults.add_argument("--seed", metavar="S", default=None,
                        help="seed of the fault generator")
    faults.add_argument("--echo", action="store_true",
                        help="echo every instruction (a half-duplex adapter without "
                             "echo cancellation)")
    faults.add_argument("--hw-error", metavar="ID:KIND[@N]", action="append", default=None,
                        help="latch a hardware fault (overload, overheating, voltage, ...) in "
                             "servo ID, from the start or after N transactions; repeatable")
    parser.set_defaults(run=run)


_FLAG_TO_OPTION = {"ids": "ids", "model": "model", "baud": "baud", "voltage": "voltage",
                   "temperature": "temperature", "drop": "drop", "corrupt": "corrupt",
                   "late": "late", "late_ms": "late-ms", "unplug_after": "unplug-after",
                   "seed": "seed", "latency_ms": "latency-ms", "position": "position",
                   "wire_timing": "wire-timing"}


def options_from_args(args):
    """The :class:`~servokin.sim.options.SimOptions` the flags describe."""
    from ..sim.options import OPTION_NAMES, OptionError, from_pairs

    pairs = {"protocol": args.protocol}
    for attribute, option in _FLAG_TO_OPTION.items():
        value = getattr(args, attribute, None)
        if value is not None:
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


def _from_arm(args) -> None:
    """With --calibration or --arm: the calibration's servos (where no flag says otherwise),
    at the arm's rest pose (the rule of mock://: simulated servos start where the arm rests,
    wherever servokin knows the arm)."""
    if args.calibration is None and args.arm == DEFAULT_ARM:
        return
    from ..controller import rest_ticks
    from .session import load_arm_and_calibration

    arm, calibration = load_arm_and_calibration(args)
    if calibration.protocol != args.protocol:
        raise UsageError(f"--protocol {args.protocol}, but the calibration's servos speak "
                         f"{calibration.protocol}")
    if args.ids is not None:
        return                           # other servos than the calibration's: centre ticks
    args.ids = ",".join(str(i) for i in calibration.ids)
    if args.model is None:
        args.model = ",".join(j.model for j in calibration.joints)
    if args.baud is None:
        args.baud = str(calibration.baud)
    ticks = rest_ticks(arm, calibration)
    args.position = ",".join(str(ticks[i]) for i in calibration.ids)


def run(args) -> int:
    if not sys.platform.startswith(("linux", "darwin", "freebsd")):
        raise PortError("sim-port needs pseudo-terminals (Linux, macOS); "
                        "use a sim:// URL instead", port="pty")
    args.position = None
    _from_arm(args)
    options = options_from_args(args)

    from ..sim.options import build_bus
    from ..sim.ptybridge import PtyBridge

    # a pty stands in for a real adapter: real timing unless asked otherwise
    bus = build_bus(options, wire_timing=True)
    stop = []

    def on_signal(signum, frame):
        stop.append(signum)

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with PtyBridge(bus) as bridge:
            print(bridge.path, flush=True)
            timing = "wire timing" if bus.wire_timing else "no wire timing"
            print(f"servokin sim-port: {options.describe()}; {timing}; fault seed "
                  f"{bus.faults.seed}; serving {bridge.path} until Ctrl-C", file=sys.stderr,
                  flush=True)
            was_plugged = True
            while not stop:
                bridge.serve_once(0.05)
                if was_plugged and bus.unplugged:
                    was_plugged = False
                    print(f"servokin sim-port: unplugged after {bus.transactions} "
                          f"transactions ({bridge.path} is gone)", file=sys.stderr, flush=True)
            bridge.drain()              # what came before the signal is counted
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    counts = bus.counts
    faults = ", ".join(f"{name} {counts[name]}" for name in
                       ("drop", "corrupt", "late", "echo", "hw-error", "unplug", "collision"))
    print(f"servokin sim-port: stopped; {counts['transactions']} transactions; "
          f"injected: {faults}", file=sys.stderr, flush=True)
    return 0
