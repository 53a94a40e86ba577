"""``servokin record FILE`` and ``servokin play FILE``: keyframes in joint space (the file
format and the timing rules are in :mod:`servokin.workflows.keyframes`).

record
    Torque off; the user moves the arm by hand. Enter captures a keyframe (``q`` then Enter,
    or the end of input, stops); with ``--rate HZ`` the pose is sampled continuously until
    Enter (or ``--duration``). The file is written atomically at the end. Ctrl-C also ends
    the recording and *keeps what was captured*: those keyframes are saved (atomically, so
    the file is either the complete new one or the old one); with nothing captured, nothing
    is written and an existing file stays as it was. An adapter pulled out mid-recording is
    waited for (:mod:`servokin.cli.replug`) and the recording goes on in the same file, torque
    still off; nothing is sampled while it is away, so the first keyframe after the gap has a
    ``time_s`` spanning it. Ctrl-C, SIGTERM, Enter (``q`` by Enter) or the end of ``--duration``
    end the wait; what was captured is saved either way.

play
    The whole file is checked before anything moves: a file that cannot be parsed, names a
    joint the arm does not have (or misses one) or asks for an angle outside a joint's
    commandable range (limits ∩ calibration) is one clear error. Then each keyframe is
    reached in joint space at up to ``--speed`` degrees per second; ``--loop`` repeats.
    Ctrl-C leaves the arm holding where it is (``--torque-off``: limp) and closes the port.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import math
import sys
import time
from pathlib import Path

from ..errors import EXIT_NOT_REACHED, PortError, ServokinError, UsageError
from ..portspec import port_spec
from . import add_command
from .argtypes import Range, whole, within
from .argtypes import duration as _duration
from .argtypes import speed as _speed
from .lineinput import LineReader, check_output, keep_unsaved
from .liveplot import add_plot_options, check_plot_options, live_plot
from .output import (emit_json, fmt_angles, is_simulated, left_words, plural, progress, shown,
                     simulated_note)
from .replug import printer, wait_for_adapter
from .session import load_arm_and_calibration, open_controller

PLAY_SPEED_DEG_S = 30.0
MAX_RATE_HZ = 100.0           # above this the bus, not the hand, sets the pace
PROGRESS_AFTER_S = 5.0        # plays planned to last longer get a progress bar
ROWS_UP_TO = 40               # keyframes per pass printed one by one; longer files: per pass


_passes = whole(1, 1_000_000, "the number of passes")
_min_rate = within(Range(0.1, math.inf, "Hz", closed_low=True), "the rate")


def _where(port: str) -> str:
    return "the simulated arm (mock://)" if port_spec(port).in_memory else port


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "record", help="record keyframes by moving the arm by hand",
        description="Torque goes off and you move the arm by hand: each Enter captures the "
                    "present pose as a keyframe; q then Enter (or Ctrl-D) saves and stops. "
                    "With --rate HZ the pose is sampled continuously until Enter (or "
                    "--duration), each keyframe with its time, so play reproduces the pace. "
                    "The file is written atomically at the end; Ctrl-C also stops and keeps "
                    "what was captured (nothing captured: nothing written). An adapter "
                    "pulled out is waited for (\"adapter gone, waiting\") and the recording "
                    "goes on once it is back, torque still off; nothing is sampled meanwhile "
                    "(--duration counts the wait). On the simulated arm (mock://, sim://) "
                    "--simulate-hand lets a simulated hand swing it.",
        example="servokin record wave.toml --port /dev/ttyUSB0          # Enter per keyframe\n"
                "servokin record swing.toml --rate 20 --duration 4 --simulate-hand")
    p.add_argument("file", metavar="FILE", help="keyframe file to write (TOML)")
    # above MAX_RATE_HZ: refused by run_record, with a hint on what rate is plenty
    p.add_argument("--rate", type=_min_rate, default=None, metavar="HZ",
                   help=f"sample continuously at HZ (0.1 to {MAX_RATE_HZ:g}) until Enter")
    p.add_argument("--duration", type=_duration, default=None, metavar="S",
                   help=f"with --rate: stop after S seconds ({_duration.range_text})")
    p.add_argument("--force", action="store_true",
                   help="replace an existing FILE without asking (never a shipped one)")
    p.add_argument("--simulate-hand", action="store_true",
                   help="mock:// and sim:// only: a simulated hand swings the arm while you "
                        "record")
    p.set_defaults(run=run_record)

    p = add_command(
        subparsers, common, "play", help="play a keyframe file on the arm",
        description="Move the arm through the keyframes of FILE, interpolated in joint space "
                    "so that no joint goes faster than --speed; a keyframe's time_s can only "
                    "make its move slower, hold_s waits there. The whole file is checked "
                    "first: a file that does not parse, names a joint the arm lacks, or asks "
                    "for an angle outside a joint's range is refused before anything moves. "
                    "Ctrl-C leaves the arm holding its position (or limp with --torque-off) "
                    "and the port closed. Exit code 1 when the arm did not arrive somewhere.",
        example="servokin play thesis-arm-walk.keyframes.toml --loop 3\n"
                "servokin play swing.toml --speed 60 --loop --plot   # until Ctrl-C\n"
                "servokin play thesis-arm-walk.keyframes.toml --save-plot walk.png")
    p.add_argument("file", metavar="FILE",
                   help="keyframe file (yours, or a shipped one such as "
                        "thesis-arm-walk.keyframes.toml)")
    p.add_argument("--speed", type=_speed, default=None, metavar="DEG_S",
                   help=f"top joint speed, {_speed.range_text} "
                        f"(default: the recorded pace where the file has times, else "
                        f"{PLAY_SPEED_DEG_S:g})")
    p.add_argument("--loop", type=_passes, nargs="?", const=0, default=1, metavar="N",
                   help=f"play N times ({_passes.range_text}); --loop alone repeats until "
                        "Ctrl-C")
    p.add_argument("--torque-off", action="store_true",
                   help="turn torque off at the end (the arm goes limp); default: hold")
    add_plot_options(p)
    p.set_defaults(run=run_play)


# -- record ---------------------------------------------------------------------------------------

def _arm_name(arm) -> str | None:
    return Path(arm.path).name if getattr(arm, "path", None) else arm.name


def run_record(args) -> int:
    from ..workflows.keyframes import QUIT_WORDS, dumps_keyframes, record, save_keyframes
    from .calibrate import _done, hand_port, simulated_hand

    if args.duration is not None and args.rate is None:
        raise UsageError("--duration goes with --rate (sampling continuously)")
    if args.rate is not None and args.rate > MAX_RATE_HZ:
        raise UsageError(f"--rate {args.rate:g} is above {MAX_RATE_HZ:g} Hz",
                         hint="the servos cannot be read faster; 10 to 50 Hz is plenty")
    simulated = port_spec(args.port).simulated
    if args.simulate_hand and not simulated:
        raise UsageError(f"--simulate-hand only works on mock:// and sim://, not on "
                         f"{args.port}: on a real arm, your hand moves the joints")
    if simulated and not args.simulate_hand:
        raise UsageError(f"on {args.port} (a simulated arm) nobody can move the servos by "
                         "hand", hint="add --simulate-hand to let a simulated hand swing them")
    if not str(args.file).lower().endswith(".toml"):
        raise UsageError(f"{args.file}: keyframe files are TOML; give a name ending in .toml")
    arm, _ = load_arm_and_calibration(args)      # bad arm or calibration: fail before asking
    reader = LineReader()
    target = check_output(args.file, force=args.force, reader=reader, what="keyframes")
    shown_port = args.port
    cleanup = None
    if simulated:
        port, cleanup = hand_port(args.port)
        args = argparse.Namespace(**{**vars(args), "port": port})
    err = sys.stderr if args.json else sys.stdout
    try:
        controller = open_controller(args, torque_off_on_exit=True)
    except BaseException:
        _done(cleanup)
        raise
    recording = None
    state = "closed"
    try:
        names = controller.arm.joint_names
        hand = simulated_hand(controller, args.port) if args.simulate_hand else None

        def started() -> None:
            print(f"servokin record: {arm.name} on {_where(shown_port)}; torque is OFF "
                  "(support the arm): move it by hand.", file=err, flush=True)
            if args.rate is None:
                print("Enter captures a keyframe; q then Enter (or Ctrl-D) saves and stops; "
                      "Ctrl-C saves what was captured.", file=err, flush=True)
            else:
                until = f"for {args.duration:g} s or " if args.duration else ""
                print(f"sampling at {args.rate:g} Hz {until}until Enter; Ctrl-C saves what "
                      "was captured.", file=err, flush=True)

        def captured(n, frame) -> None:
            for joint, angle in zip(controller.calibration.joints, frame.pose_deg):
                lo, hi = joint.angle_range_deg
                if not lo - 0.05 <= angle <= hi + 0.05:
                    print(f"warning: keyframe {n}: {joint.joint} at {angle:.1f}° is outside "
                          f"{lo:.1f}..{hi:.1f}°; play will refuse the file until it is "
                          "edited", file=sys.stderr, flush=True)
            if args.json:
                emit_json({"type": "keyframe", "keyframe": n, "pose_deg": list(frame.pose_deg),
                           "time_s": frame.time_s})
            elif args.rate is None:
                print(f"keyframe {n}: {fmt_angles(names, frame.pose_deg)}", flush=True)

        def stop() -> bool:
            # Enter stops; the end of the input does too, unless --duration says when.
            ready = reader.line_ready()
            return ready and not (reader.ended and args.duration is not None)

        def no_quit_typed() -> bool:
            # while the adapter is away: q (or the end of input) stops, Enter cannot
            # capture anything
            typed, line = reader.poll()
            if typed and (line is None or line.strip().lower() in QUIT_WORDS):
                return False
            if typed:
                print("not captured: the adapter is gone (still waiting)", file=err,
                      flush=True)
            return True

        if args.rate is None:
            give_up = "q then Enter or Ctrl-C saves what was captured"
        else:
            give_up = (("giving up when --duration ends; " if args.duration else "")
                       + "Enter or Ctrl-C saves what was captured")
        show_adapter = printer(args, give_up=give_up, out=err)

        def adapter(event) -> None:
            show_adapter(event)
            if event.state == "gave_up":          # --duration, Enter, q
                print(f"gave up waiting for the adapter after {event.waited_s:.1f} s",
                      file=err, flush=True)
            elif event.state == "reconnected" and args.rate is None:
                print("that keyframe was not captured: press Enter to capture it again",
                      file=err, flush=True)

        recording = record(controller, rate_hz=args.rate, duration_s=args.duration,
                           next_line=reader.read_line, stop=stop,
                           keep_waiting=no_quit_typed if args.rate is None else None,
                           hand=hand, on_start=started, on_capture=captured,
                           on_event=adapter)
        state = controller.close(torque_off=True)
    finally:
        controller.close(torque_off=True)
        _done(cleanup)
    count = len(recording.frames)
    gaps_s = recording.away_s
    if count:
        how = "a simulated hand" if args.simulate_hand else "hand"
        pace = f"sampled at {args.rate:g} Hz" if args.rate else "one keyframe per Enter"
        stamp = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
        frames = recording.recorder.keyframe_file(arm=_arm_name(arm))
        comment = (f"Recorded with `servokin record` on {shown_port} ({how}, {pace}), "
                   f"{stamp}.\nPlay it with: servokin play {args.file}")
        try:
            save_keyframes(frames, target, comment=comment)
        except ServokinError as error:
            # a full disk, the folder gone: what was captured is kept all the same
            keep_unsaved(dumps_keyframes(frames, comment=comment), target, error,
                         what="the recorded keyframes",
                         lost=f"the recording ({plural(count, 'keyframe')})",
                         hint="copy it where you want it, then play it with: servokin play "
                              "FILE")
    if args.json:
        emit_json({"type": "summary", "file": str(target) if count else None,
                   "keyframes": count, "rate_hz": args.rate,
                   "interrupted": recording.interrupted, "left": state,
                   "reconnects": len(gaps_s), "away_s": [round(g, 3) for g in gaps_s]})
    else:
        if recording.interrupted:
            print("interrupted", file=sys.stderr)
        if gaps_s:
            away = ", ".join(f"{g:.1f} s" for g in gaps_s)
            print(f"the adapter was away {plural(len(gaps_s), 'time')} ({away}): nothing was "
                  "captured meanwhile" + (", and the next keyframe's time_s spans the gap"
                                          if args.rate else ""), flush=True)
        if count:
            print(f"wrote {shown(target)}: {plural(count, 'keyframe')}; the arm is "
                  f"left {left_words(state)}. Play it with: servokin play {shown(args.file)}")
        else:
            print(f"nothing was captured, so {shown(target)} was not written; the arm is left "
                  f"{left_words(state)}", file=sys.stderr)
    if recording.interrupted:
        raise KeyboardInterrupt
    if recording.failure is not None:
        raise recording.failure
    return 0 if count else EXIT_NOT_REACHED


# -- play -----------------------------------------------------------------------------------------

ROW_FMT = "{:>4}  {:>3}  {:<10}  {:<48}  {:>7}  {}"


def run_play(args) -> int:
    from ..workflows.keyframes import check_in_range, load_keyframes, planned_duration_s, play

    check_plot_options(args)
    arm, calibration = load_arm_and_calibration(args)
    frames = load_keyframes(args.file, arm)
    file_name = Path(frames.path or args.file).name
    check_in_range(frames, calibration)          # before the port is even opened
    loops = None if args.loop == 0 else args.loop
    # a recording (keyframes with time_s) plays at its own pace unless --speed says otherwise
    recorded_pace = args.speed is None and any(f.time_s is not None for f in frames.keyframes)
    speed = PLAY_SPEED_DEG_S if args.speed is None else args.speed
    count = len(frames.keyframes)
    names = arm.joint_names
    one_by_one = count <= ROWS_UP_TO
    played = []
    started = time.monotonic()
    interrupted = False
    with open_controller(args, speed_deg_s=speed,
                         torque_off_on_exit=args.torque_off) as controller:
        # The servos stop by themselves if this process freezes or dies mid-play (pauses
        # keep it fed); close() clears it.
        controller.arm_watchdog()
        start_deg = controller.present_deg()
        # The first pass starts from wherever the arm is; the others from the last keyframe.
        first_s = planned_duration_s(frames, start_deg, speed)
        again_s = planned_duration_s(frames, frames.keyframes[-1].pose_deg, speed)
        planned_s = None if loops is None else first_s + again_s * (loops - 1)
        if not args.json:
            if loops is None:
                passes = f"until Ctrl-C, about {again_s:.1f} s a pass"
            else:
                passes = (f"{loops} pass{'es' if loops != 1 else ''}, at least "
                          f"{planned_s:.1f} s")
            pace = (f"at the recorded pace (elsewhere up to {speed:g}°/s)" if recorded_pace
                    else f"joints at up to {speed:g}°/s")
            print(f"servokin play: {shown(file_name)} ({plural(count, 'keyframe')}"
                  f"{', smooth' if frames.smooth else ''}) on {_where(args.port)}; {pace}; "
                  f"{passes}", flush=True)
            if one_by_one:
                print(ROW_FMT.format("pass", "#", "name", "commanded", "time s", "").rstrip(),
                      flush=True)
        total = None if loops is None else count * loops
        long_play = planned_s is not None and planned_s > PROGRESS_AFTER_S
        bar = (progress("playing", total) if long_play and total and not args.json
               else contextlib.nullcontext(lambda done, total: None))
        title = f"servokin play: {file_name}"
        with live_plot(args, controller, title=title, keep_open=True), bar as update:
            def on_keyframe(record):
                played.append(record)
                if args.json:
                    emit_json(record.to_json())
                elif one_by_one:
                    status = "" if record.reached else "did not arrive"
                    if record.clamped:
                        status = "clamped " + ", ".join(record.clamped)
                    print(ROW_FMT.format(record.loop, record.index, shown(record.name or "", 40),
                                         fmt_angles(names, record.commanded_deg, 1),
                                         f"{record.duration_s:.2f}", status).rstrip(),
                          flush=True)
                elif record.index == count:
                    print(f"pass {record.loop} done", flush=True)
                if total is not None:
                    update(len(played), total)

            remaining = loops
            try:
                while True:
                    try:
                        play(controller, frames, speed_deg_s=speed, loops=remaining,
                             recorded_pace=recorded_pace, on_keyframe=on_keyframe)
                        break
                    except PortError as error:
                        wait_for_adapter(args, controller, error)
                        # the pass that was cut short is played again from its start
                        done = sum(1 for r in played if r.index == count)
                        remaining = None if loops is None else max(1, loops - done)
            except KeyboardInterrupt:
                interrupted = True
        state = controller.close()
    duration = time.monotonic() - started
    missed = sum(1 for r in played if not r.reached)
    if args.json:
        emit_json({"type": "summary", "file": frames.path, "keyframes": count,
                   "played": len(played), "passes": loops, "speed_deg_s": speed,
                   "recorded_pace": recorded_pace,
                   "not_reached": missed, "duration_s": round(duration, 3), "left": state,
                   "interrupted": interrupted, "simulated": is_simulated(args.port)})
    else:
        if interrupted:
            print(f"interrupted after {plural(len(played), 'keyframe')}",
                  flush=True)
        print(f"played {plural(len(played), 'keyframe')} in {duration:.1f} s"
              + (f", {missed} not reached" if missed else "")
              + f"; the arm is left {left_words(state)}{simulated_note(args.port)}",
              flush=True)
    if interrupted:
        raise KeyboardInterrupt
    return EXIT_NOT_REACHED if missed else 0
