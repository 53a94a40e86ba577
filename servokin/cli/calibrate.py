"""``servokin calibrate``: the calibration wizard in a terminal (steps in
``servokin.workflows.calibration_wizard``), and conversions to and from LeRobot's calibration
files (``--from-lerobot``, ``--to-lerobot``)."""

from __future__ import annotations

import argparse
import datetime
import os
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from ..errors import ServokinError, UsageError
from ..portspec import port_spec
from ..resources import DEFAULT_ARM, resolve
from . import add_command
from .lineinput import LineReader, check_output, keep_unsaved
from .output import emit_json, left_words, shown, table
from .session import load_arm_and_calibration, open_controller

if TYPE_CHECKING:
    from rich.live import Live

    from ..workflows.calibration_wizard import WizardIO

_SPINNER = "⠋⠙⠹⠸⠼⠴⠦⠧⠇⠏"
_REDRAW_S = 0.1


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "calibrate", help="the calibration wizard (zero, range, direction)",
        description="Measure a calibration by hand: torque goes off; you put the arm in its "
                    "zero pose (Enter), move every joint through its whole range while a live "
                    "table shows each joint's minimum, present and maximum tick (Enter), and "
                    "turn each joint the positive way so the wizard can see its direction "
                    "(Enter). The servo ids, models, protocol and baud rate come from "
                    "--calibration (default: the arm's shipped example). The new file is "
                    "written atomically, only at the very end; Ctrl-C at any point leaves the "
                    "old file untouched and the torque off. On the simulated arm (mock://, "
                    "sim://) nobody can move the servos: --simulate-hand lets a simulated hand "
                    "do it.\n\n"
                    "LeRobot: --from-lerobot FILE.json converts a LeRobot calibration file "
                    "(per motor: id, drive_mode, homing_offset, range_min, range_max) into "
                    "servokin's TOML with the same angles (LeRobot's degrees; the gripper in "
                    "its 0..100, closed..open); --to-lerobot FILE.json writes the calibration "
                    "of --calibration as a LeRobot file. Neither moves anything. A LeRobot "
                    "file also works directly: --calibration FILE.json.",
        example="servokin calibrate --port /dev/ttyUSB0 --calibration thesis-arm-xl430.toml "
                "--output my-arm.toml\nservokin calibrate --simulate-hand      # try it on "
                "the simulated arm\nservokin --arm so101-arm.toml calibrate --from-lerobot "
                "my_follower.json -o my-so101.toml\nservokin --calibration my-so101.toml "
                "calibrate --to-lerobot back.json")
    p.add_argument("--output", "-o", metavar="FILE", default=None,
                   help="where to write the calibration (default: the --calibration file when "
                        "it is your own, else <arm>-calibration.toml beside your own arm "
                        "file, else in the current folder); an existing file is replaced only "
                        "after a yes (or --force), a shipped file only after a yes")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --output file without asking (never a shipped "
                        "one)")
    p.add_argument("--simulate-hand", action="store_true",
                   help="mock:// and sim:// only: a simulated hand moves the simulated servos "
                        "at each step (you still press Enter)")
    lerobot = p.add_mutually_exclusive_group()
    lerobot.add_argument("--from-lerobot", metavar="FILE.json", default=None,
                         help="convert this LeRobot calibration file to servokin's TOML "
                              "(--output, default <name>.toml in the current folder); the "
                              "servo models come from the arm's own calibration (--arm, or "
                              "the shipped arm with the file's joint names)")
    lerobot.add_argument("--to-lerobot", metavar="FILE.json", default=None,
                         help="write the --calibration file as a LeRobot calibration file; "
                              "homing offsets the calibration does not record are read from "
                              "the servos on --port")
    p.set_defaults(run=run_calibrate)


# -- talking to a person --------------------------------------------------------------------------

class ConsoleIO:
    """The wizard's :class:`~servokin.workflows.calibration_wizard.WizardIO` on a terminal (or a pipe)."""

    def __init__(self, reader: LineReader, stream=None) -> None:
        from rich.console import Console

        self.reader = reader
        self.stream = sys.stdout if stream is None else stream
        self.console = Console(file=self.stream, highlight=False, soft_wrap=True)
        self.live: Live | None = None
        self._last_draw = -1.0

    def say(self, text: str) -> None:
        self.console.print(text)

    def _ask(self, text: str) -> None:
        self.console.print(f"[bold]{text}[/bold]" if self.console.is_terminal else text)

    def wait_enter(self, step) -> None:
        self.show_step(step)
        self.wait_line(step)

    def show_step(self, step) -> None:
        self._ask(step.text)

    def wait_line(self, step) -> None:
        if self.reader.read_line() is None:
            raise UsageError(f"the input ended during the {step.kind} step, before the wizard "
                             "finished; nothing was written",
                             hint="run it on a terminal, or pipe one line per step")

    def begin_range(self, step, quiet: bool = False) -> None:
        if not quiet:
            self._ask(step.text)
        self._last_draw = -1.0
        if self.console.is_terminal:
            from rich.live import Live

            self.live = Live(console=self.console, auto_refresh=False, transient=True)
            self.live.start()

    def range_done(self) -> bool:
        return self.reader.line_ready()

    def _table(self, sampler, elapsed_s: float, final: bool):
        t = table("joint", "id>", "min>", "present>", "max>", "range ticks>", "range °>")
        for entry in sampler.joints.values():
            t.add_row(entry.joint, str(entry.servo_id), str(entry.min_tick), str(entry.present),
                      str(entry.max_tick), str(entry.span), f"{entry.span_deg:.1f}")
        # The rate only means something after a while (two readings in 0.0 s is not 14,000/s).
        rate = f" ({sampler.samples / elapsed_s:.0f} per second)" if elapsed_s >= 0.5 else ""
        spin = "" if final else _SPINNER[sampler.samples % len(_SPINNER)] + " "
        t.caption = (f"{spin}{sampler.samples} readings in {elapsed_s:.1f} s"
                     f"{rate}" + ("" if final else
                                                   "; press Enter when every joint has been "
                                                   "through its whole range"))
        return t

    def show_range(self, sampler, elapsed_s: float) -> None:
        if self.live is None or elapsed_s - self._last_draw < _REDRAW_S:
            return
        self._last_draw = elapsed_s
        self.live.update(self._table(sampler, elapsed_s, final=False), refresh=True)

    def end_range(self, sampler, elapsed_s: float) -> None:
        if self.live is not None:
            self.live.stop()
            self.live = None
        self.console.print(self._table(sampler, elapsed_s, final=True))


class HandIO:
    """Wraps an IO so that a :class:`~servokin.workflows.simulated_hand.SimulatedHand` moves the servos at each
    step before the person presses Enter (and the range step lasts until its sweep is done)."""

    def __init__(self, inner: ConsoleIO, hand) -> None:
        self.inner = inner
        self.hand = hand

    def say(self, text: str) -> None:
        self.inner.say(text)

    def wait_enter(self, step) -> None:
        self.inner.show_step(step)
        if step.kind == "zero":
            self.hand.to_zero()
            self.inner.say("(simulated hand: the arm is now in its zero pose)")
        elif step.kind == "direction":
            self.hand.nudge_positive(step.joint)
            self.inner.say(f"(simulated hand: turned {step.joint} the positive way)")
        self.inner.wait_line(step)

    def begin_range(self, step) -> None:
        self.inner.say(step.text)
        self.inner.say("(simulated hand: sweeping every joint from one stop to the other; "
                       "sampling lasts until it is done and you pressed Enter)")
        self.hand.start_sweep()
        self._pressed = False
        self.inner.begin_range(step, quiet=True)

    def range_done(self) -> bool:
        swept = not self.hand.busy or self.hand.update()
        self._pressed = self._pressed or self.inner.range_done()
        return swept and self._pressed

    def show_range(self, sampler, elapsed_s: float) -> None:
        self.inner.show_range(sampler, elapsed_s)

    def end_range(self, sampler, elapsed_s: float) -> None:
        self.inner.end_range(sampler, elapsed_s)


# -- the command -----------------------------------------------------------------------------------

def _arm_reference(args, arm, template, output: Path) -> str:
    """The ``arm`` key of the new file: the shipped name for shipped arms, else a path
    relative to the new file's folder."""
    if args.arm == DEFAULT_ARM and not args.calibration:
        return Path(DEFAULT_ARM).name
    arm_file = Path(arm.path) if arm.path else resolve(args.arm, what="arm file")
    if arm_file.resolve().parent == Path(resolve(DEFAULT_ARM, what="arm file")).resolve().parent:
        return arm_file.name
    try:
        return os.path.relpath(arm_file.resolve(), output.resolve().parent)
    except ValueError:  # another drive on Windows
        return str(arm_file.resolve())


def default_output(args, arm) -> Path:
    """Where the new calibration goes without --output: the --calibration file itself when it
    is the user's own (recalibrating it), else ``<arm>-calibration.toml`` beside the user's own
    arm file (where ``--arm`` alone finds it), else in the current folder (never among the
    shipped files)."""
    from ..resources import is_shipped

    if args.calibration:
        own = resolve(args.calibration, what="calibration file")
        if not is_shipped(own):
            return own
    arm_file = Path(arm.path) if arm.path else None
    name = f"{arm_file.stem if arm_file else arm.name}-calibration.toml"
    if arm_file is not None and not is_shipped(arm_file):
        return arm_file.parent / name
    return Path(name)


def hand_port(port: str) -> tuple[str, Callable[[], None] | None]:
    """(URL to open, what to call when done) for ``--simulate-hand`` on the simulated port
    ``port``: the hand reaches the servos from outside, so a ``sim://`` bus without a name is
    published under one for this run (:meth:`PortSpec.shared
    <servokin.portspec.PortSpec.shared>`); ``mock://`` is the controller's own bus."""
    spec = port_spec(port)
    if spec.problem is not None:
        raise UsageError(f"--port: {spec.problem}")
    if spec.in_memory:
        return port, None
    shared = spec.shared("calibrate", name=f"servokin-calibrate-{os.getpid()}")
    return shared.url, shared.cleanup


def simulated_hand(controller, port: str):
    """A :class:`~servokin.workflows.simulated_hand.SimulatedHand` on the simulated servos
    ``controller`` drives, opened on ``port`` (as :func:`hand_port` gave it)."""
    from ..workflows.simulated_hand import SimulatedHand

    return SimulatedHand(port_spec(port).simulated_bus(controller.bus), controller.calibration,
                         clock=controller.clock, sleep=controller.sleep)


def _done(cleanup: Callable[[], None] | None) -> None:
    if cleanup is not None:
        cleanup()


def run_calibrate(args) -> int:
    from ..calibration import load_calibration, save_calibration
    from ..calibration.lerobot import is_lerobot_file
    from ..workflows.calibration_wizard import CalibrationWizard

    if (args.from_lerobot or args.to_lerobot) and args.simulate_hand:
        raise UsageError("--simulate-hand is for the wizard; --from-lerobot and --to-lerobot "
                         "convert files and move nothing")
    if args.output and is_lerobot_file(args.output):
        # a .json calibration is read as LeRobot's: TOML in it could never be read again
        raise UsageError(f"--output {shown(args.output)}: calibrate writes servokin's TOML "
                         "calibration, and a .json file is read as a LeRobot one; give a name "
                         "ending in .toml", hint="then write the LeRobot file from it: "
                                                 "servokin --calibration NAME.toml calibrate "
                                                 "--to-lerobot NAME.json")
    if args.from_lerobot:
        return run_from_lerobot(args)
    if args.to_lerobot:
        if args.output:
            raise UsageError("--to-lerobot names the file to write; give no --output")
        return run_to_lerobot(args)

    arm, template = load_arm_and_calibration(args)
    simulated = port_spec(args.port).simulated
    if simulated and not args.simulate_hand:
        raise UsageError(f"on {args.port} (a simulated arm) nobody can move the servos by "
                         "hand", hint="add --simulate-hand to let a simulated hand move them, "
                                      "or give --port for a real arm")
    if args.simulate_hand and not simulated:
        raise UsageError(f"--simulate-hand only works on mock:// and sim://, not on "
                         f"{args.port}: on a real arm, your hand moves the joints")
    reader = LineReader()
    output = check_output(args.output or default_output(args, arm), force=args.force,
                          reader=reader, what="calibration")
    text_stream = sys.stderr if args.json else sys.stdout
    io = ConsoleIO(reader, text_stream)
    io.say(f"servokin calibrate: {arm.name} on {args.port}; servos "
           + ", ".join(f"{j.joint} = id {j.servo_id} ({j.model})" for j in template.joints)
           + f"; the result goes to {output}")
    if simulated:
        io.say("This is the SIMULATED arm: a simulated hand moves its servos at each step; "
               "press Enter when asked.")
    cleanup = None
    shown_port = args.port
    if simulated:
        port, cleanup = hand_port(args.port)
        args = argparse.Namespace(**{**vars(args), "port": port})
    try:
        controller = open_controller(args, torque_off_on_exit=True)
    except BaseException:
        _done(cleanup)
        raise
    try:
        wizard_io: WizardIO = io
        if args.simulate_hand:
            wizard_io = HandIO(io, simulated_hand(controller, args.port))
        wizard = CalibrationWizard(controller, wizard_io)
        try:
            calibration = wizard.run()
        except KeyboardInterrupt:
            controller.close(torque_off=True)
            print(f"calibration cancelled: {shown(output)} was not written; torque is off",
                  file=sys.stderr)
            raise
        calibration = replace(calibration, arm=_arm_reference(args, arm, template, output))
        stamp = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
        how = f"a simulated hand on {shown_port}" if simulated else f"by hand on {shown_port}"
        comment = (
            f"Calibration of {arm.name}, measured with `servokin calibrate` ({how}), {stamp}.\n"
            "zero_tick: the tick at joint angle 0; direction: 1 when the ticks grow with the "
            "angle, -1 otherwise;\nmin_tick..max_tick: the range the joint was moved through. "
            "Commands never leave it.")
        try:
            save_calibration(calibration, output, comment=comment)
        except ServokinError as error:
            controller.close(torque_off=True)
            _keep_measurement(calibration, comment, output, error)
        saved = load_calibration(output, arm)
        state = controller.close(torque_off=True)
    finally:
        controller.close(torque_off=True)
        _done(cleanup)
    samples = wizard.ranges.samples if wizard.ranges else 0
    if args.json:
        emit_json({"file": str(output), "port": shown_port, "arm": arm.name,
                   "samples": samples, "left": state, "joints": {
                       j.joint: {"id": j.servo_id, "model": j.model, "zero_tick": j.zero_tick,
                                 "direction": j.direction, "min_tick": j.min_tick,
                                 "max_tick": j.max_tick,
                                 "range_deg": [round(v, 2) for v in j.angle_range_deg]}
                       for j in saved.joints}})
        return 0
    t = table("joint", "id>", "zero>", "direction>", "min>", "max>", "usable range°")
    for j in saved.joints:
        lo, hi = j.angle_range_deg
        t.add_row(j.joint, str(j.servo_id), str(j.zero_tick), f"{j.direction:+d}",
                  str(j.min_tick), str(j.max_tick), f"{lo:.1f}..{hi:.1f}")
    io.console.print(t)
    io.say(f"wrote {shown(output)} (the arm is left {left_words(state)}); use it with "
           f"--calibration {shown(output)}")
    return 0


def _keep_measurement(calibration, comment: str, output: Path, error: ServokinError):
    """The save failed (a read-only folder, a full disk): a measurement is never lost
    (:func:`~servokin.cli.lineinput.keep_unsaved`)."""
    from ..calibration import dumps_calibration

    keep_unsaved(dumps_calibration(calibration, comment=comment), output, error,
                 what="the measured calibration", lost="the measurement",
                 hint="copy it where you want it, then use it with --calibration FILE")


# -- LeRobot files -----------------------------------------------------------------------------------

def _arm_key(arm, output: Path) -> str:
    """The ``arm`` key of a converted file: a shipped arm by its name, another by its path
    relative to the new file's folder."""
    from ..resources import is_shipped

    arm_file = Path(arm.path)
    if is_shipped(arm_file):
        return arm_file.name
    try:
        return os.path.relpath(arm_file.resolve(), output.resolve().parent)
    except ValueError:  # another drive on Windows
        return str(arm_file.resolve())


def _joints_json(calibration) -> dict:
    return {j.joint: {"id": j.servo_id, "model": j.model, "unit": j.unit,
                      "zero_tick": j.zero_tick, "direction": j.direction,
                      "min_tick": j.min_tick, "max_tick": j.max_tick,
                      "ticks_per_deg": j.ticks_per_deg, "homing_offset": j.homing_offset,
                      "range": [round(v, 3) for v in j.angle_range_deg]}
            for j in calibration.joints}


def _unit_label(joint) -> str:
    return "%" if joint.unit == "percent" else "°"


def run_from_lerobot(args) -> int:
    from ..calibration import load_calibration, save_calibration
    from ..calibration.lerobot import is_lerobot_file

    source = Path(args.from_lerobot).expanduser()
    if not is_lerobot_file(source):
        raise UsageError(f"--from-lerobot takes a LeRobot calibration file (.json), not "
                         f"{source}")
    arm, calibration = load_arm_and_calibration(
        argparse.Namespace(**{**vars(args), "calibration": str(source)}))
    output = check_output(args.output or Path(source.stem + ".toml"), force=args.force,
                          reader=LineReader(), what="calibration")
    calibration = replace(calibration, arm=_arm_key(arm, output))
    stamp = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    save_calibration(calibration, output, comment=(
        f"Calibration of {arm.name}, converted from the LeRobot calibration {source.name} by "
        f"`servokin calibrate --from-lerobot`, {stamp}.\n"
        "Angles are LeRobot's: zero_tick is the middle of each range and ticks_per_deg = "
        "4095/360 (its degrees);\nthe gripper (unit = \"percent\") reads LeRobot's 0..100, "
        "closed..open. homing_offset is what each servo's\nHoming_Offset register must hold "
        "(LeRobot writes it when it calibrates); servokin checks it at connect."))
    saved = load_calibration(output, arm)
    if args.json:
        emit_json({"file": str(output), "from": str(source), "arm": arm.name,
                   "joints": _joints_json(saved)})
        return 0
    out = console_for(args)
    t = table("joint", "id>", "model", "homing offset>", "range ticks", "zero>", "range")
    for j in saved.joints:
        lo, hi = j.angle_range_deg
        t.add_row(j.joint, str(j.servo_id), j.model, str(j.homing_offset),
                  f"{j.min_tick}..{j.max_tick}", f"{j.zero_tick:g}",
                  f"{lo:.1f}..{hi:.1f}{_unit_label(j)}")
    out.print(t)
    out.print(f"wrote {shown(output)}; use it with --calibration {shown(output)} (or give "
              f"the JSON file itself: --calibration {shown(source)})", markup=False)
    return 0


def run_to_lerobot(args) -> int:
    from ..calibration.lerobot import save_lerobot
    from .session import open_plain_bus

    arm, calibration = load_arm_and_calibration(args)
    output = check_output(args.to_lerobot, force=args.force, reader=LineReader(),
                          what="LeRobot calibration")
    offsets = None
    read_from = None
    unknown = [j for j in calibration.joints if j.homing_offset is None]
    if unknown:
        # The ticks of this calibration were measured with whatever offset the servos hold:
        # that value (not a guessed 0) is what LeRobot must write back.
        read_from = args.port
        with open_plain_bus(args, calibration.protocol, calibration.baud, calibration,
                            arm) as bus:
            offsets = {j.servo_id: bus.read(j.servo_id, "Homing_Offset") for j in unknown}
    export = save_lerobot(calibration, output, offsets)
    if args.json:
        emit_json({"file": str(output), "calibration": calibration.path,
                   "homing_offsets_read_from": read_from, "motors": export.data,
                   "differences": export.differences})
        return 0
    out = console_for(args)
    for joint, text in export.differences.items():
        print(f"servokin: warning: {joint}: LeRobot's angles will differ: {text}",
              file=sys.stderr)
    where = f" (homing offsets read from the servos on {read_from})" if read_from else ""
    out.print(f"wrote {shown(output)}{where}: {len(export.data)} motors"
              + ("" if export.differences else ", with the same angles in LeRobot"),
              markup=False)
    return 0


def console_for(args):
    from .output import console

    return console(stderr=bool(args.json))
