"""First contact with real hardware: ``servokin ports``, ``servokin setup``, ``servokin doctor``.

The work is done in :mod:`servokin.workflows.adapters` (ports), :mod:`servokin.workflows.setup` (setup) and
:mod:`servokin.workflows.doctor` (doctor); this module only parses options, asks and prints.

JSON contract (scripts rely on these keys; more may be added, none renamed):

    ports:  {"ports": [{"device", "description", "vid", "pid", "usb", "serial_number",
             "manufacturer", "product", "chip", "kind", "servo_adapter", "can_open",
             "latency_timer_ms", "users", "advice": [{"topic", "message", "commands"}]}],
             "brltty": {"installed", "running", "orphans"}, "advice": [...]}
            --wait: {"new": [port objects as above], "timeout_s": s}
    setup:  {"port", "ok", "quit", "error", "joints": [{"joint", "id", "baud", "result",
             "ok", "verified", "found": {"id", "baud", "protocol", "model", "model_number",
             "firmware"} | null, "changes": [...], "warnings": [...], "message"}]}
    doctor: {"port", "ok", "summary", "checks": [{"name", "ok", "message", "hint", "id",
             "joint", ...measured values}]}

Exit codes: 0 all well; 1 nothing appeared (ports --wait) or setup left joints undone
(skipped, quit); 2 bad input; 3 something is wrong with the hardware (doctor found a
problem, setup failed); 130 Ctrl-C.
"""

from __future__ import annotations

import sys
from typing import Callable

from ..errors import EXIT_HARDWARE, EXIT_NOT_REACHED, EXIT_OK, PortError, UsageError
from . import add_command
from .argtypes import timeout as _seconds
from .hints import error_lines, error_text, render
from .output import QUOTE_LIMIT, emit_json, progress, shown
from ..portspec import port_spec
from .session import load_arm_and_calibration

PORTS_EXAMPLE = """\
servokin ports
servokin ports --wait            # then plug the adapter in: servokin names it
servokin ports --json"""

SETUP_EXAMPLE = """\
servokin setup --port /dev/ttyUSB0 --calibration my-arm.toml
servokin setup --port /dev/ttyUSB0 --joint elbow --yes     # the elbow servo is connected
servokin setup                                             # a simulated bench of new servos"""

DOCTOR_EXAMPLE = """\
servokin doctor --port /dev/ttyUSB0 --calibration my-arm.toml
servokin doctor --port /dev/ttyUSB0 --fix --json
servokin doctor --port "sim://?baud=57600,1000000,1000000&voltage=3:5.2\""""


MAX_READS = 10_000
#: Off a terminal, how often a long search says how far it got (seconds).
PLAIN_PROGRESS_S = 5.0


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "ports", help="the serial adapters here, and what blocks them",
        description="List the serial ports: device, USB vendor:product id, serial number, "
                    "the chip and whether it looks like a servo adapter (U2D2, FTDI, CH340, "
                    "CP210x...), whether you may open it (and the command that fixes it), "
                    "the FTDI latency timer (and how to lower it to 1 ms), programs holding "
                    "the port, and brltty, which grabs CH340 adapters. With --wait, wait for "
                    "an adapter to be plugged in and name it.",
        example=PORTS_EXAMPLE)
    p.add_argument("--wait", action="store_true",
                   help="wait until an adapter is plugged in (or re-plugged) and name it")
    p.add_argument("--timeout", type=_seconds, default=60.0, metavar="S",
                   help=f"how long --wait waits, in seconds, {_seconds.range_text} (default 60)")
    p.set_defaults(run=run_ports)

    p = add_command(
        subparsers, common, "setup", help="give new servos their ids and baud rate, one by one",
        description="Set up a new arm one servo at a time. For each joint of the calibration: "
                    "connect only that joint's servo and press Enter; servokin finds it at any "
                    "id, baud rate and protocol, shows its model and firmware, writes the id "
                    "and baud rate the calibration expects (torque off first) and checks it "
                    "answers there. A servo already set up is left alone, so it is safe to "
                    "stop (Ctrl-C never leaves a servo half changed) and run again. On "
                    "mock:// (the default) a simulated bench plugs in a brand-new servo for "
                    "each joint.",
        example=SETUP_EXAMPLE)
    p.add_argument("--joint", action="append", metavar="NAME", default=None,
                   help="set up only this joint (repeat for several); default: every joint")
    p.add_argument("--yes", "-y", action="store_true",
                   help="do not wait for Enter: the servo to set up is connected already; "
                        "answer yes to questions; stop at the first problem (for scripts)")
    p.add_argument("--no-full-scan", dest="full_scan", action="store_false",
                   help="look only at the likely ids (the joint's, 1 and the arm's), not at "
                        "every id when those are silent")
    p.set_defaults(run=run_setup)

    p = add_command(
        subparsers, common, "doctor", help="find out what is wrong with the arm's bus",
        description="Check, in order: the port opens; each servo answers at its id and the "
                    "calibrated baud rate (if not, where it answers instead); the model "
                    "matches the calibration; input voltage and temperature are within the "
                    "servo's limits; hardware errors (overload, overheating...) in words, with "
                    "a reboot offered where the protocol has one; the time a read takes "
                    "against what the baud rate allows (the USB latency timer). Exit code 0 "
                    "when all is well, 3 when something is wrong.",
        example=DOCTOR_EXAMPLE)
    p.add_argument("--fix", action="store_true",
                   help="reboot servos that report a hardware error, without asking (their "
                        "torque goes off: support the arm)")
    p.add_argument("--reads", type=int, default=10, metavar="N",
                   help=f"reads to time for the round-trip check, 1 to {MAX_READS} "
                        "(default 10)")
    p.set_defaults(run=run_doctor)


# -- reading answers from the person ----------------------------------------------------------


def read_line(prompt: str) -> str:
    """Ask on standard error (standard output stays for the record); EOFError at the end of
    input."""
    sys.stderr.write(prompt)
    sys.stderr.flush()
    line = sys.stdin.readline()
    if not line:
        sys.stderr.write("\n")
        raise EOFError
    return line.strip()


def ask_yes_no(question: str, read: Callable[[str], str] = read_line) -> bool:
    try:
        return read(f"{question} [y/N] ").lower() in ("y", "yes")
    except EOFError:
        return False


# -- ports -----------------------------------------------------------------------------------


def _port_lines(info) -> list[str]:
    lines = [f"{info.device}  {info.kind}"]
    usb = []
    if info.usb:
        usb.append(f"usb {info.usb}")
    if info.serial_number:
        usb.append(f"serial number {shown(info.serial_number, QUOTE_LIMIT)}")
    if info.description and info.description != "n/a" and info.description not in info.kind:
        # the strings a USB device reports about itself: shown escaped, like all such text
        usb.append(f"\"{shown(info.description, QUOTE_LIMIT)}\"")
    if usb:
        lines.append("  " + ", ".join(usb))
    state = [f"servo adapter: {'likely' if info.servo_adapter else 'no'}"]
    state.append("you can open it: " + {True: "yes", False: "NO", None: "not checked"}[
        info.can_open])
    if info.latency_timer_ms is not None:
        slow = " (slow)" if info.latency_timer_ms > 1 else " (good)"
        state.append(f"latency timer: {info.latency_timer_ms} ms{slow}")
    lines.append("  " + "; ".join(state))
    for advice in info.advice:
        lines.extend(_advice_lines(advice, indent="  "))
    return lines


def _advice_lines(advice, indent: str = "") -> list[str]:
    lines = [f"{indent}! {render(advice.message, advice.remedies)}"]
    lines.extend(f"{indent}    {command}" for command in advice.commands)
    return lines


def _advice_json(advice) -> dict:
    return {**advice.to_json(), "message": render(advice.message, advice.remedies)}


def run_ports(args, *, host=None, clock=None, sleep=None) -> int:
    from ..workflows import adapters

    host = host or adapters.Host()
    if args.wait:
        return _wait(args, host, clock=clock, sleep=sleep)
    report = adapters.survey(host)
    if args.json:
        data = report.to_json()
        data["advice"] = [_advice_json(a) for a in report.advice]
        emit_json(data)
        return EXIT_OK
    lines = []
    count = len(report.ports)
    likely = len(report.adapters)
    if count:
        lines.append(f"{count} serial port(s), {likely} of them likely a servo adapter:")
        for info in report.ports:
            lines.append("")
            lines.extend(_port_lines(info))
    for advice in report.advice:
        lines.append("")
        lines.extend(_advice_lines(advice))
    print("\n".join(lines))
    return EXIT_OK


def _wait(args, host, *, clock=None, sleep=None) -> int:
    import time

    from ..workflows import adapters

    def on_change(event: str, device: str) -> None:
        if event == "gone" and not args.json:
            print(f"{device} went away (unplugged)", file=sys.stderr, flush=True)

    print(f"Plug the adapter in now (waiting up to {args.timeout:g} s; Ctrl-C stops).",
          file=sys.stderr, flush=True)
    new = adapters.wait_for_new_port(host, timeout_s=args.timeout, clock=clock or time.monotonic,
                                     sleep=sleep or time.sleep, on_change=on_change)
    if args.json:
        emit_json({"new": [p.to_json() for p in new], "timeout_s": args.timeout})
        return EXIT_OK if new else EXIT_NOT_REACHED
    if not new:
        lines = [f"No new serial port appeared within {args.timeout:g} s. Check the USB cable "
                 "(some carry power only) and try another USB socket; on Linux `sudo dmesg "
                 "--follow` shows what the kernel sees as you plug it in."]
        state = adapters.brltty_state(host)
        if state.relevant:
            lines.extend(_advice_lines(state.advice()))
        print("\n".join(lines))
        return EXIT_NOT_REACHED
    lines = ["New: this is your adapter." if len(new) == 1 else
             f"{len(new)} new ports appeared:"]
    for info in new:
        lines.append("")
        lines.extend(_port_lines(info))
    lines.append("")
    lines.append(f"Use it with --port {new[0].device}")
    print("\n".join(lines))
    return EXIT_OK


# -- setup -------------------------------------------------------------------------------------


class TerminalSetupUI:
    """Asks at the terminal; prompts on standard error, the record on standard output."""

    interactive = True

    def __init__(self, *, quiet: bool = False, read: Callable[[str], str] = read_line,
                 show_progress: bool = True) -> None:
        self.quiet = quiet
        self.read = read
        self.show_progress = show_progress

    def note(self, text: str) -> None:
        if not self.quiet:
            print(f"  {text}", flush=True)

    def connect(self, target, number: int, total: int, problem) -> str:
        if problem is not None:
            print(f"  problem: {problem}", file=sys.stderr, flush=True)
            prompt = ("  Fix it and press Enter to look again (s = skip this joint, "
                      "q = quit): ")
        else:
            if not self.quiet:
                print(f"Joint {number}/{total} {target.joint}: target {target.where} "
                      f"({target.spec.name})", flush=True)
            prompt = (f"  Connect ONLY the servo of {target.joint} and power it, then press "
                      "Enter (s = skip, q = quit): ")
        while True:
            try:
                answer = self.read(prompt).lower()
            except EOFError:
                return "quit"
            if answer in ("", "y", "yes", "go"):
                return "go"
            if answer in ("s", "skip"):
                return "skip"
            if answer in ("q", "quit"):
                return "quit"
            prompt = "  Press Enter when connected, s to skip this joint, q to quit: "

    def confirm(self, question: str) -> bool:
        return ask_yes_no("  " + question, self.read)

    def progress(self, description: str, total: int):
        if not self.show_progress:
            from contextlib import nullcontext

            return nullcontext(lambda done, total: None)
        # off a terminal (a script, a log) a line every few seconds: a search of every id
        # takes a minute on real hardware, which must not look like a hang
        return progress(f"  {description}", total,
                        plain_every_s=None if self.quiet else PLAIN_PROGRESS_S)


class ScriptedSetupUI(TerminalSetupUI):
    """``--yes``: the servo is connected already; questions are answered yes; the first
    problem stops the run."""

    interactive = False

    def connect(self, target, number: int, total: int, problem) -> str:
        if not self.quiet:
            print(f"Joint {number}/{total} {target.joint}: target {target.where} "
                  f"({target.spec.name}); using the servo connected now (--yes)", flush=True)
        return "go"

    def confirm(self, question: str) -> bool:
        self.note(question + " yes (--yes)")
        return True


def run_setup(args, *, ui=None, opener=None, on_connect=None) -> int:
    from ..workflows.probe import opener_for
    from ..workflows.setup import run_setup as procedure, targets

    arm, calibration = load_arm_and_calibration(args)
    try:
        targets(calibration, args.joint)  # bad --joint or an impossible rate: before anything
    except UsageError as error:
        raise UsageError(f"--joint: {error.message}") from None
    if ui is None:
        ui = (ScriptedSetupUI if args.yes else TerminalSetupUI)(quiet=args.json)
    bench = None
    if opener is None:
        # a simulated port may come with a bench that plugs in new servos (mock://)
        bench = port_spec(args.port).new_servo_bench(calibration)
        if bench is not None:
            opener = opener_for(args.port, sim_buses=bench.buses, purpose="setup")
            on_connect = on_connect or bench.connect
            if not args.json:
                first = calibration.joints[0].spec
                from ..workflows.probe import factory_baud

                print(f"mock:// is a simulated bench: each time a joint's servo is to be "
                      f"connected, a brand-new {first.name} (id 1, {factory_baud(first)} "
                      "bps) is plugged in for it. Nothing is kept after this run; use --port "
                      "for a real adapter.", flush=True)
        else:
            opener = opener_for(args.port, purpose="setup")
    try:
        report = procedure(calibration, opener, ui, joints=args.joint, on_connect=on_connect,
                           full_scan=args.full_scan)
    except PortError as error:
        from ..workflows import adapters

        device = adapters.local_device(opener.label)
        if device is None:
            raise
        raise PortError(error.message, port=device,
                        hint=adapters.port_hint(adapters.Host(), device),
                        remedies=(adapters.LIST_PORTS,)) from None
    finally:
        opener.close()
    if args.json:
        emit_json({"port": opener.label, "ok": report.ok, "quit": report.quit,
                   "error": None if report.error is None else error_text(report.error),
                   "joints": [_outcome_json(o) for o in report.outcomes]})
    else:
        _print_setup_summary(report, opener.label)
    if report.error is not None:
        print(error_lines(report.error), file=sys.stderr)
        return report.error.exit_code
    return EXIT_OK if report.ok else EXIT_NOT_REACHED


def _warnings(outcome) -> list[str]:
    from ..workflows.setup import CHECK_ARM

    return [render(w, (CHECK_ARM,)) for w in outcome.warnings]


def _outcome_json(outcome) -> dict:
    return {**outcome.to_json(), "warnings": _warnings(outcome)}


SETUP_DETAILS_WIDTH = 40  # what the details column holds beside the others at 80 columns


def _print_setup_summary(report, label: str) -> None:
    from .output import console, table

    for outcome in report.outcomes:
        for warning in _warnings(outcome):
            print(f"  note ({outcome.joint}): {warning}")
    if not report.outcomes:
        print("Nothing was set up.")
        return
    t = table("joint", "id>", "baud>", "result", "details")
    notes = []
    for o in report.outcomes:
        details = (", ".join(o.changes) if o.changes else
                   ("verified" if o.verified else o.message))
        if len(details) > SETUP_DETAILS_WIDTH:
            # a whole error message wrapped into the column, line by line, at 80 columns
            if report.error is None or details not in (error_text(report.error),
                                                        str(report.error)):  # that follows
                notes.append(f"{o.joint}: {details}")
            details = "see below"
        t.add_row(o.joint, str(o.target_id), str(o.target_baud), o.result, details)
    out = console()
    out.print()
    out.print(t)
    for note in notes:
        out.print(note, soft_wrap=True)
    done = sum(1 for o in report.outcomes if o.ok)
    tail = ""
    if report.quit:
        tail = "; stopped before the end (run `servokin setup` again to go on)"
    elif not report.ok and report.error is None:
        tail = "; run `servokin setup --joint NAME` for the others"
    out.print(f"{done} of {len(report.outcomes)} servo(s) set up on {label}{tail}")


# -- doctor --------------------------------------------------------------------------------------


def arm_sim_bus(arm, calibration):
    """The calibrated arm as a simulated bus at its rest pose (what ``mock://`` holds)."""
    buses = port_spec("mock://").arm_at_rest(arm, calibration) or {}
    return buses[calibration.protocol]


def run_doctor(args, *, opener=None, host=None, confirm=None, timer=None, sleep=None) -> int:
    import time

    from ..workflows import adapters
    from ..workflows.doctor import diagnose, summary
    from ..workflows.probe import opener_for

    if not 1 <= args.reads <= MAX_READS:
        raise UsageError(f"--reads must be at least 1 and at most {MAX_READS}, not "
                         f"{args.reads}")
    arm, calibration = load_arm_and_calibration(args)
    if opener is None:
        # on mock:// the calibrated arm at rest, as a command that opens the port finds it
        opener = opener_for(args.port, purpose="doctor",
                            sim_buses=port_spec(args.port).arm_at_rest(arm, calibration))
    if confirm is None and not args.fix and not args.json and sys.stdin.isatty():
        confirm = ask_yes_no
    try:
        checks = diagnose(args.port, calibration, opener=opener, host=host or adapters.Host(),
                          fix=args.fix, confirm=confirm, timer=timer or time.perf_counter,
                          sleep=sleep or time.sleep, reads=args.reads,
                          progress=None if args.json else progress)
    finally:
        opener.close()
    ok = all(c.ok for c in checks)
    if args.json:
        emit_json({"port": opener.label, "ok": ok, "summary": summary(checks),
                   "checks": [{**c.to_json(), "hint": render(c.hint, c.remedies)}
                              for c in checks]})
    else:
        lines = []
        for c in checks:
            mark = "ok     " if c.ok else "PROBLEM"
            lines.append(f"{mark}  {c.name:<15} {c.message}")
            if c.hint and (not c.ok or c.name == "round_trip"):
                lines.append(f"{'':<9}{'':<16}-> {render(c.hint, c.remedies)}")
        lines.append("")
        lines.append(summary(checks) + ("" if ok else ": see the lines marked PROBLEM"))
        print("\n".join(lines))
    return EXIT_OK if ok else EXIT_HARDWARE
