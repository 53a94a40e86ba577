"""The ``servokin`` command.

Each command group lives in its own module under ``servokin.cli`` and exposes
``register(subparsers, common)``: it adds its sub-commands with ``set_defaults(run=...)``.
``run(args)`` returns an exit code (``None`` means 0) and raises ``ServokinError`` for every
failure a user can meet; ``main`` prints that as one line and exits with its code.

The global options (``--port``, ``--arm``, ``--calibration``, ``--json``) are accepted both
before and after the command name: ``servokin --json fk 0 0 0`` and ``servokin fk 0 0 0 --json``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__
from ..errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, ServokinError, UsageError
from ..resources import DEFAULT_ARM

# Command-group modules, in the order their commands appear in --help.
COMMAND_MODULES = (
    "servokin.cli.demo",
    "servokin.cli.kin",
    "servokin.cli.arm",
    "servokin.cli.servos",
    "servokin.cli.estop",
    "servokin.cli.registers",
    "servokin.cli.jog",
    "servokin.cli.calibrate",
    "servokin.cli.gripper",
    "servokin.cli.mirror",
    "servokin.cli.poses",
    "servokin.cli.walk",
    "servokin.cli.plot",
    "servokin.cli.hardware",
    "servokin.cli.simport",
    "servokin.cli.path",
)

DEFAULT_PORT = "mock://"

DESCRIPTION = """\
Kinematics and a safe controller for hobby serial-bus servo arms
(Dynamixel Protocol 1.0/2.0, Feetech STS/SCS). Without --port, everything runs on a
simulated arm, so every command can be tried without hardware."""

EPILOG = """\
examples:
  servokin demo                       the simulated arm reaches for a floating ball
  servokin fk 30 0 45                 where the hand is for these joint angles (degrees)
  servokin ik 2.0 5.5 2.0 --json      joint angles that put the hand at (2.0, 5.5, 2.0)
  servokin move 2.0 5.5 2.0           move the (simulated) arm's hand there
  servokin jog                        drive the hand with the keyboard
  servokin walk                       the study's whole figure walks; its hands reach
  servokin ports                      which serial adapter is yours (real hardware)
  servokin --port /dev/ttyUSB0 doctor what is wrong with a real arm's bus
  servokin help COMMAND               what a command does, with an example

exit codes: 0 ok, 1 goal not reached, 2 bad input, 3 hardware/bus trouble, 129 hung up
(SIGHUP), 130 interrupted (Ctrl-C), 131 quit (SIGQUIT), 138 emergency stop (servokin stop
from another terminal), 143 terminated (SIGTERM); after each signal the arm is left in its
defined state first"""


def _add_global_options(parser: argparse.ArgumentParser, *, suppress: bool) -> None:
    def default(value):
        return argparse.SUPPRESS if suppress else value

    group = parser.add_argument_group("global options")
    group.add_argument("--port", metavar="URL", default=default(DEFAULT_PORT),
                       help="serial port or pyserial URL: /dev/ttyUSB0, COM3, sim://..., "
                            "socket://host:port; default mock:// (the simulated arm)")
    group.add_argument("--arm", metavar="FILE", default=default(DEFAULT_ARM),
                       help=f"arm description (TOML or URDF); default {DEFAULT_ARM}")
    group.add_argument("--calibration", metavar="FILE", default=default(None),
                       help="calibration file (servo ids, zero ticks, ranges), or a LeRobot "
                            "calibration file (.json)")
    group.add_argument("--json", action="store_true", default=default(False),
                       help="print machine-readable JSON instead of text")
    group.add_argument("--patience", metavar="S", type=_seconds, default=default(None),
                       help="how long a servo may give no good reply before a move or "
                            "stream gives up (lost or garbled replies are retried until "
                            "then); default 0.5")
    group.add_argument("--patience-tries", metavar="N", type=_tries, default=default(None),
                       help="or give up after N failed transactions in a row")


def _seconds(text: str) -> float:
    from .argtypes import number

    value = number(text)
    if not 0 <= value <= 3600:
        raise argparse.ArgumentTypeError(f"a time in seconds, 0..3600, not {text!r}")
    return value


def _tries(text: str) -> int:
    from .argtypes import positive_int

    return positive_int(text)


class _Parser(argparse.ArgumentParser):
    """Bad options are one line, like every other error (no usage dump above it: a value
    out of range reads the same whether argparse or the command finds it), and end with
    where to read more."""

    def error(self, message: str):
        from .output import QUOTE_LIMIT, shown

        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {shown(message, 4 * QUOTE_LIMIT)} "
                                  f"(see {self.prog} --help)\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="servokin", description=DESCRIPTION, epilog=EPILOG,
                     formatter_class=_Formatter)
    parser.add_argument("--version", action="version", version=f"servokin {__version__}")
    _add_global_options(parser, suppress=False)

    common = _Parser(add_help=False)
    _add_global_options(common, suppress=True)

    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers, common)
    helper = subparsers.add_parser(
        "help", help="what a command does, with an example: servokin help COMMAND",
        description="Print the help of servokin, or of a command (servokin help move is "
                    "servokin move --help; servokin help arm show, of an action).",
        formatter_class=_Formatter)
    helper.add_argument("topic", nargs="*", metavar="COMMAND",
                        help="a command (and its action); none: every command")
    helper.set_defaults(run=lambda args: _print_help(parser, args.topic))
    return parser


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _print_help(parser: argparse.ArgumentParser, topic: list[str]) -> int:
    """``servokin help [COMMAND [ACTION]]``: that parser's help on standard output."""
    words = ["servokin"]
    for word in topic:
        choices = _subcommands(parser)
        if word not in choices:
            known = ", ".join(name for name in choices if name != "help")
            raise UsageError(f"{' '.join(words)} has no command {word!r}" if choices else
                             f"{' '.join(words)} has no actions",
                             hint=f"one of {known}" if choices else None)
        parser = choices[word]
        words.append(word)
    parser.print_help(sys.stdout)
    return 0


def add_command(subparsers, common, name: str, *, help: str, description: str,
                example: str) -> argparse.ArgumentParser:
    """Add one sub-command with the shared look: a description, an example, global options."""
    return subparsers.add_parser(
        name, help=help, description=description, parents=[common],
        epilog="example:\n" + "\n".join("  " + line for line in example.strip().splitlines()),
        formatter_class=_Formatter)


def main(argv: list[str] | None = None) -> int:
    # Every stop signal (Ctrl-C, SIGTERM from kill or a service manager, SIGHUP from a closed
    # terminal, SIGQUIT) ends a command the way Ctrl-C does, so the same clean-up runs, and
    # none that follows cuts it short; SIGUSR1 is the e-stop another servokin sends. The
    # exit code says which (128 + the signal's number, as a shell reports it).
    from ..controller.signals import POLICY

    with POLICY.installed(quiet_after_stop=argv is None):   # None: the program itself
        try:
            return _main(argv)
        except KeyboardInterrupt as stop:  # while building the parser (imports) too
            return _stopped(stop, POLICY.received)


def _stopped(stop: KeyboardInterrupt, received: list[str]) -> int:
    """The line and the exit code of a command ended by a stop signal (``stop``, or a plain
    KeyboardInterrupt raised again after a command's own clean-up: then the first signal
    received says which)."""
    from ..controller.signals import EXIT_CODES, WORDS

    name = getattr(stop, "name", None) or (received[0] if received else "SIGINT")
    print(f"servokin: {WORDS.get(name, 'interrupted')}", file=sys.stderr)
    return EXIT_CODES.get(name, EXIT_INTERRUPTED)


def _main(argv) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "run", None) is None:
        # `servokin` alone: what there is to do, as `servokin --help` says it
        parser.print_help(sys.stdout)
        return 0
    try:
        code = args.run(args)
    except ServokinError as error:
        from .hints import error_lines

        # errors quote what they were given (a file's line, a name, a URL): no control
        # character of it reaches the terminal, and no megabyte of it either
        print(error_lines(error), file=sys.stderr)
        return error.exit_code
    except BrokenPipeError:
        # Output piped into `head` and the like: not an error of ours.
        return 0
    return 0 if code is None else int(code)
