"""``servokin walk``: the study's whole figure walking its rectangle while the arm whose
workspace holds the ball reaches for it (:mod:`servokin.workflows.walk`), shown in the walk
view (:mod:`servokin.plot.walkview`). Kinematics only: no servo is involved.

Without ``--frames`` it opens the live view until Esc (or Ctrl-C). With ``--frames N`` it runs
N frames without a window, as fast as they can be computed, prints where the figure got to and
writes ``--save-plot`` (the last frame) and ``--save-frames`` (every frame) when asked; with
neither save option no Qt is started at all.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..errors import ConfigError, UsageError
from . import add_command
from .argtypes import Range, number, whole, within
from .output import emit_json, fmt_point, shown

HUMAN_ARM = "human.toml"
MAX_FRAMES = 1_000_000
MAX_SAVED_FRAMES = 20_000       # each is a PNG of about 40 kB


MAX_SIDE = 1e4                  # arm units: far beyond any view, still finite arithmetic
_frames = whole(1, MAX_FRAMES, "the number of frames")
_side = within(Range(0.0, MAX_SIDE, "arm units"), "a side of the path")
_fps = within(Range(1.0, 240.0, "frames per second", closed_low=True), "the frame rate")


def _speed(text: str) -> float:
    from ..workflows.walk import MAX_SPEED

    return within(Range(0.0, MAX_SPEED, "times the study's pace"), "the speed")(text)


def register(subparsers, common) -> None:
    from ..workflows.walk import DEFAULT_PATH_SIZE

    p = add_command(
        subparsers, common, "walk", help="the study's whole figure walks; its hands reach "
                                         "for the ball",
        description="The study's figure (human.toml) walks a rectangle on the floor by forward "
                    "kinematics: its timer gains 5 a frame (times --speed), the next skeleton "
                    "of human-walk.keyframes.toml comes every 1000 (one every 200 frames), the "
                    "figure moves timer/1000 along the path and turns 90° at each corner. The "
                    "arm whose workspace holds the ball reaches for it, one step of CCD or the "
                    "Jacobian method a frame. Keys in the view: arrows and Page Up/Down move "
                    "the ball, 2 CCD/Jacobian, e one step, space reaching on/off, 1 shows or "
                    "hides the figure, w a s d turn the view, z u zoom, p pause, Esc quits. "
                    "With --frames N it runs without a window and prints where the figure "
                    "got to (add --save-plot or --save-frames for images). Kinematics only: "
                    "no servo moves.",
        example="servokin walk\n"
                "servokin walk --frames 1200 --save-plot walk.png\n"
                "servokin walk --path-size 6 4 --speed 4 --frames 400 --save-frames frames/\n"
                "servokin walk --frames 600 --json")
    p.add_argument("--path-size", nargs=2, type=_side, metavar=("W", "H"), default=None,
                   help=f"the rectangle's width (x) and depth (z), each {_side.range_text} "
                        f"(default "
                        f"{DEFAULT_PATH_SIZE[0]:g} {DEFAULT_PATH_SIZE[1]:g})")
    p.add_argument("--frames", type=_frames, metavar="N", default=None,
                   help=f"run N frames ({_frames.range_text}) without a window, then print "
                        "where the figure is")
    p.add_argument("--speed", type=_speed, metavar="S", default=1.0,
                   help="times the study's pace, above 0 and at most 100 (default 1: +5 on "
                        "the timer a frame)")
    p.add_argument("--method", choices=("ccd", "jacobian"), default="ccd",
                   help="how the reaching arm steps towards the ball (default ccd; key 2)")
    p.add_argument("--ball", nargs=3, type=number, metavar=("X", "Y", "Z"), default=None,
                   help="where the ball floats, in the figure's frame (x left, y up, z "
                        "forward; default 1.4 5.2 2.0, before the left shoulder)")
    p.add_argument("--walk-file", metavar="FILE", default=None,
                   help="the skeletons (default: <arm>-walk.keyframes.toml beside the arm)")
    p.add_argument("--save-plot", metavar="FILE.png", default=None,
                   help="write the last frame to an image (needs --frames; no display needed)")
    p.add_argument("--save-frames", metavar="DIR", default=None,
                   help="write every frame to DIR/frame-00001.png ... (needs --frames)")
    p.add_argument("--fps", type=_fps, metavar="N", default=60.0,
                   help=f"frames per second of the live view, {_fps.range_text} (default 60)")
    p.set_defaults(run=run)


def figure_files(args):
    """(arm, arm file, walk keyframe file) for the options: the arm is human.toml unless
    --arm names another figure; the walk file the one beside the arm."""
    from ..kinematics import load_arm
    from ..resources import DEFAULT_ARM, resolve
    from ..workflows.walk import FIGURE_TIPS, is_figure

    arm_name = HUMAN_ARM if args.arm == DEFAULT_ARM else args.arm
    arm_path = resolve(arm_name, what="arm file")
    arm = load_arm(arm_path)
    if not is_figure(arm):
        raise ConfigError(f"{arm.name} is not a whole figure: the walk needs the end effectors "
                          + ", ".join(FIGURE_TIPS), path=arm_path,
                          hint="servokin walk uses human.toml when --arm is not given")
    walk = getattr(args, "walk_file", None)
    if walk is None:
        beside = arm_path.with_name(f"{arm_path.stem}-walk.keyframes.toml")
        if not beside.is_file():
            raise ConfigError("no walk keyframe file beside the arm", path=beside,
                              hint="give one with --walk-file FILE")
        return arm, arm_path, beside
    return arm, arm_path, resolve(walk, what="walk keyframe file")


def _check_options(args) -> None:
    from ..plot import PlotError, check_save_path

    if args.frames is None:
        for name in ("save_plot", "save_frames"):
            if getattr(args, name) is not None:
                flag = "--" + name.replace("_", "-")
                raise UsageError(f"{flag} needs --frames N (the live view runs until Esc)",
                                 hint=f"servokin walk --frames 1200 {flag} ...")
        return
    if args.frames > MAX_FRAMES:
        raise UsageError(f"--frames: at most {MAX_FRAMES}, not {args.frames}")
    if args.save_plot is not None:
        try:
            args.save_plot = str(check_save_path(args.save_plot))
        except PlotError as error:
            raise PlotError(f"--save-plot: {error.message}", hint=error.hint) from None
    if args.save_frames is not None:
        folder = Path(args.save_frames).expanduser()
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"--save-frames: {folder} is a file, not a folder")
        if args.frames > MAX_SAVED_FRAMES:
            raise UsageError(f"--save-frames: at most {MAX_SAVED_FRAMES} frames are written, "
                             f"not {args.frames}", hint="lower --frames")
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise UsageError(f"--save-frames: cannot make the folder {folder}: "
                             f"{error.strerror or error}") from None
        args.save_frames = str(folder)


def run(args) -> int:
    from ..workflows.walk import DEFAULT_BALL, DEFAULT_PATH_SIZE, Walk, load_skeletons

    _check_options(args)
    arm, arm_path, walk_path = figure_files(args)
    skeletons, names = load_skeletons(arm, walk_path)
    ball = DEFAULT_BALL if args.ball is None else tuple(args.ball)
    if not all(math.isfinite(v) for v in ball):
        raise UsageError(f"--ball: the ball's place must be three finite numbers, not {ball}")
    # Bad sizes and speeds fail here, before any window.
    walk = Walk(arm, skeletons, skeleton_names=names, speed=args.speed, method=args.method,
                path_size=args.path_size or DEFAULT_PATH_SIZE,
                ball=ball)
    saved: list[str] = []
    if args.frames is not None and args.save_plot is None and args.save_frames is None:
        walk.step(args.frames)
        summary = walk.summary()
    else:
        from ..plot import run_walk

        if args.frames is None:
            from ..plot import PlotError, display_problem, require_plot

            require_plot()
            problem = display_problem()
            if problem:
                raise PlotError(problem, hint="run it without a window: servokin walk "
                                              "--frames 1200 --save-plot walk.png")
        if args.frames is None and not args.json:
            print(f"servokin walk: {arm.name} on the {walk.width:g} x {walk.depth:g} "
                  f"rectangle; Esc in the window (or Ctrl-C) ends it", file=sys.stderr,
                  flush=True)
        result = run_walk(arm_path, walk_path, path_size=(walk.width, walk.depth),
                          speed=args.speed, method=args.method, ball=ball, frames=args.frames,
                          save_path=args.save_plot, frames_dir=args.save_frames,
                          show=args.frames is None, fps=args.fps,
                          title=f"servokin walk: {arm.name}")
        summary, saved = result["summary"], result["saved"]
    if args.json:
        emit_json({**summary, "arm": arm.name, "saved_plot": args.save_plot,
                   "saved_frames": sum(1 for p in saved if p != args.save_plot)})
        return 0
    print(describe(summary, arm.units))
    frames_saved = [p for p in saved if p != args.save_plot]
    if frames_saved:
        print(f"saved   {len(frames_saved)} frames in {shown(args.save_frames)}")
    if args.save_plot is not None and args.save_plot in saved:
        print(f"saved   {shown(args.save_plot)}")
    return 0


def describe(summary: dict, units: str) -> str:
    """The walk's summary as the lines ``servokin walk`` prints."""
    s = summary
    perimeter = 2 * sum(s["path_size"])
    skeleton = s["skeleton"]
    lines = [
        f"walked  {s['frames']} frames (timer {s['timer']:g}, +{5 * s['speed']:g} a frame): "
        f"{s['distance']:.3f} {_unit(units, s['distance'])} along the "
        f"{s['path_size'][0]:g} x {s['path_size'][1]:g} rectangle ({perimeter:g} "
        f"{_unit(units, perimeter)} around), {s['corners']} corner"
        f"{'' if s['corners'] == 1 else 's'} turned",
        f"now at  {fmt_point(s['position'], 3)} facing {_facing(s['heading_deg'])}; pose "
        f"{skeleton['from']} -> {skeleton['to']} {100 * skeleton['fraction']:.0f} %",
    ]
    if s["ball"] is None:
        lines.append("ball    none")
    else:
        hand = s["reaching_hand"]
        taken = ", ".join(f"{h} {n}" for h, n in s["reach_frames"].items())
        if hand is None:
            lines.append(f"ball    {fmt_point(s['ball'], 2)} (figure frame): out of reach of "
                         f"both hands; frames reaching: {taken}")
        else:
            lines.append(f"ball    {fmt_point(s['ball'], 2)} (figure frame): {hand} reaches "
                         f"it by {s['method']}, {s['hand_error'][hand]:.4f} {units} away; "
                         f"frames reaching: {taken}")
    return "\n".join(lines)


def _unit(units: str, value: float) -> str:
    """An arm's length unit after a number: a symbol as it is ("m"), a word ("unit", as
    the study's arms have it) in the plural but after exactly 1."""
    return f"{units}s" if units.isalpha() and len(units) > 2 and value != 1 else units


def _facing(heading_deg: float) -> str:
    return {90.0: "+x", 0.0: "+z", -90.0: "-x", 180.0: "-z"}.get(float(heading_deg),
                                                                 f"{heading_deg:g}°")
