"""``servokin fk`` and ``servokin ik``: the kinematics on the command line (no servos involved).

JSON contract (scripts rely on these keys; more may be added, none renamed):

    fk: {"tip": [x, y, z], "tip_name": "...", "joints": {name: [x, y, z], ...},
         "tips": {...}, "units": "..."}
    ik: {"target": [...], "angles_deg": [...], "tip": [...], "error": e, "iterations": n,
         "converged": true|false, "solver": "...", "joint_names": [...], "tip_name": "...",
         "restarts": n, "searches": n, "tolerance": t, "units": "...", "message": "..."}
        an unreachable target (with --json) prints the closest pose with "converged": false,
        "reachable": false and "nearest": [x, y, z], and the error line on stderr; a full
        orientation (--quat, --rpy) adds "orientation", "orientation_goal" (quaternions w, x,
        y, z), "orientation_error_deg", "orientation_tolerance_deg", "met", "priority".

Exit codes: 0 converged, 1 not converged or out of reach, 2 bad input.
"""

from __future__ import annotations

import math
import sys
import textwrap
from pathlib import Path

from ..errors import EXIT_NOT_REACHED, ConfigError, UnreachableError, UsageError
from . import add_command
from . import argtypes
from .hints import error_lines, error_text
from .output import QUOTE_LIMIT, _fixed, fmt_point, json_text, shown

FK_EXAMPLE = """\
servokin fk 30 0 45
servokin fk 0 20 90 --json
servokin fk 10 20 30 0 0 0 --arm calibration/upper-body.toml
servokin fk 0 0 0 0 0 0 --arm so101-arm.toml --tip wrist_link"""

IK_EXAMPLE = """\
servokin ik 2.0 5.5 2.0
servokin ik 2.0 5.5 2.0 --solver ccd --json
servokin ik 2.0 5.5 2.0 --solver jacobian --gain 0.2 --start 0 0 60
servokin ik 150 40 120 --arm calibration/so100-arm.toml
servokin ik --from-file targets.csv --json       # one x,y,z per line
servokin ik --json -- -1e3 5 2                   # -- before a target like -1e3
servokin ik 0.25 0 0.05 --arm so101-arm.toml --pitch -90   # gripper straight down
servokin ik 0.3 0.05 0.15 --arm so101-arm.toml --approach 1 0 0 --roll 30 --json
servokin ik 0.4 0.1 0.5 --arm ur5.urdf --quat 0 1 0 0          # tool flange pointing down
servokin ik 0.4 0.1 0.5 --arm ur5.urdf --rpy 180 0 0 --orientation-tol 0.5"""


def add_pose_options(parser) -> None:
    """--approach, --pitch and --roll: the pose goals of ``ik`` and ``move``."""
    parser.add_argument("--approach", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
                        help="the tool axis should point along this direction (base frame, "
                             "any length); JSON adds 'approach' and 'approach_error_deg'. A "
                             "direction the arm cannot take at the target exits 1 naming the "
                             "nearest it can take there")
    parser.add_argument("--pitch", type=float, metavar="DEG",
                        help="instead of --approach: the tool axis in the vertical plane "
                             "through the target, pointing away from the base, DEG above the "
                             "horizontal (-90 points straight down, 0 level)")
    parser.add_argument("--roll", type=float, metavar="DEG",
                        help="the angle of the joint that turns the tool about its axis "
                             "(the SO-101's wrist_roll)")
    parser.add_argument("--quat", nargs=4, type=float, metavar=("W", "X", "Y", "Z"),
                        help="the tip frame's full orientation in the base frame, a quaternion "
                             "scalar first (any length but zero); JSON adds 'orientation', "
                             "'orientation_goal' (quaternions w, x, y, z) and "
                             "'orientation_error_deg'. An orientation the arm cannot take at "
                             "the target exits 1 naming the nearest found there")
    parser.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"),
                        help="instead of --quat: the orientation as the URDF's fixed-axis "
                             "roll, pitch and yaw in degrees, R = Rz(yaw) Ry(pitch) Rx(roll)")
    parser.add_argument("--orientation-tol", type=ORIENTATION_TOL, metavar="DEG",
                        help="the angle from the goal orientation that counts as reached, "
                             f"{ORIENTATION_TOL.range_text} (default 0.1)")
    parser.add_argument("--priority", choices=("position", "orientation"), default=None,
                        help="with --quat or --rpy, where both cannot be met: meet the "
                             "position and come as near the orientation as the arm can "
                             "there (default), or the other way round; --best-effort or "
                             "--json then show that pose, 'met' naming what was met")
    parser.add_argument("--weights", nargs=2, type=float, metavar=("WP", "WO"),
                        help="with --quat or --rpy, instead of a priority: the pose of least "
                             "WP²·error² + WO²·angle² (per arm unit, per radian), a "
                             "compromise that is never refused")


#: The orientation tolerance's range (degrees).
ORIENTATION_TOL = argtypes.within(argtypes.Range(0.0, 180.0, "degrees"),
                                  "the orientation tolerance")


def pose_options(args) -> dict:
    """The pose-goal keywords of solve() and move_to() from the parsed options."""
    if args.approach is not None and args.pitch is not None:
        raise UsageError("give --approach or --pitch, not both")
    out = orientation_options(args)
    if out and (args.approach is not None or args.pitch is not None
                or args.roll is not None):
        raise UsageError("give --quat or --rpy, or --approach, --pitch and --roll, not both "
                         "(a full orientation holds the tool axis and its roll too)")
    if args.approach is not None:
        out["approach"] = tuple(args.approach)
    if args.pitch is not None:
        out["pitch_deg"] = args.pitch
    if args.roll is not None:
        out["roll_deg"] = args.roll
    return out


def orientation_options(args) -> dict:
    """``orientation`` (a quaternion, or the rotation of --rpy), ``orientation_tol_deg``,
    ``priority`` and ``weights`` from the parsed options (empty without --quat or --rpy)."""
    from ..kinematics.rotations import orientation_from_rpy_deg

    if args.quat is not None and args.rpy is not None:
        raise UsageError("give --quat or --rpy, not both")
    if args.quat is None and args.rpy is None:
        given = [name for name, value in (("--orientation-tol", args.orientation_tol),
                                          ("--priority", args.priority),
                                          ("--weights", args.weights)) if value is not None]
        if given:
            raise UsageError(f"{given[0]} goes with a full orientation: give --quat or --rpy "
                             "too")
        return {}
    if args.priority is not None and args.weights is not None:
        raise UsageError("give --priority or --weights, not both")
    out: dict = {"orientation": (tuple(args.quat) if args.quat is not None
                                 else orientation_from_rpy_deg(*args.rpy))}
    if args.orientation_tol is not None:
        out["orientation_tol_deg"] = args.orientation_tol
    if args.priority is not None:
        out["priority"] = args.priority
    if args.weights is not None:
        out["weights"] = tuple(args.weights)
    return out


def register(subparsers, common) -> None:
    from ..kinematics import SOLVERS

    fk = add_command(
        subparsers, common, "fk", help="joint angles (degrees) -> joint and tip positions",
        description=_wrap("Forward kinematics: where every joint and end effector is for "
                          "the given joint angles, in degrees, one per joint of the arm in the "
                          "file's order (a prismatic joint takes its value in the arm's "
                          "units)."),
        example=FK_EXAMPLE)
    fk.add_argument("angles", nargs="+", type=float, metavar="ANGLE",
                    help="one angle in degrees per joint, in the arm file's order")
    fk.add_argument("--tip", metavar="NAME",
                    help="the end effector (any link of a URDF arm) that 'tip' reports "
                         "(default: the arm file's)")
    fk.set_defaults(run=run_fk)

    ik = add_command(
        subparsers, common, "ik", help="target point -> joint angles (inverse kinematics)",
        description=_wrap("Inverse kinematics: joint angles that put an end effector at "
                          "X Y Z (in the arm's units). The default solver 'auto' uses the "
                          "closed form where the arm allows it and damped least squares with "
                          "seeded restarts elsewhere; the others run the named method (with "
                          "restarts after stalls). Joint limits hold at every step. Give the "
                          "target before options that take several values (--start); a "
                          "negative number in exponent form (-1e3) reads as an option, so put "
                          "-- before such a target. Exit code 0 when converged, 1 when not "
                          "converged or out of reach (the error names the nearest reachable "
                          "point), 2 for bad input."),
        example=IK_EXAMPLE)
    ik.add_argument("target", nargs="*", type=float, metavar="X Y Z",
                    help="target position (three numbers)")
    ik.add_argument("--solver", choices=SOLVERS, default="auto",
                    help="IK method (default auto)")
    ik.add_argument("--gain", type=argtypes.gain, metavar="G",
                    help=f"step gain, {argtypes.gain.range_text}; for 'jacobian' the study's "
                         "convergence coefficient (default 0.1 there, the study's, and 0.5 with a "
                         "pose goal: --approach, --pitch or --roll; 1 elsewhere)")
    ik.add_argument("--tol", type=argtypes.tolerance, metavar="T",
                    help=f"distance that counts as reached, {argtypes.tolerance.range_text} "
                         "(default: the arm file's tolerance)")
    ik.add_argument("--max-iter", type=argtypes.max_iter, metavar="N",
                    help=f"iteration budget over all searches, {argtypes.max_iter.range_text} "
                         "(1 = exactly one step)")
    ik.add_argument("--start", nargs="+", type=float, metavar="A",
                    help="start pose in degrees (default: the rest pose)")
    ik.add_argument("--tip", metavar="NAME",
                    help="end effector, or any link of a URDF arm (default: the arm file's "
                         "tip; on an arm with several and none named, the one that can reach)")
    ik.add_argument("--best-effort", action="store_true",
                    help="for a target out of reach, print the closest pose instead of an error")
    ik.add_argument("--path", action="store_true",
                    help="with --json, add 'path_deg': every intermediate pose")
    add_pose_options(ik)
    ik.add_argument("--from-file", metavar="FILE",
                    help="solve one 'x,y,z' per line (# comments and blank lines skipped; "
                         "'-' reads standard input)")
    ik.set_defaults(run=run_ik)


def _wrap(text: str) -> str:
    return textwrap.fill(text, width=88)


def _load(args):
    from ..kinematics import load_arm

    return load_arm(args.arm)


def _vec(values) -> list[float]:
    return [float(v) for v in values]


# -- fk ----------------------------------------------------------------------------------------

def run_fk(args) -> int:
    arm = _load(args)
    if len(args.angles) != len(arm.joint_names):
        raise UsageError(f"fk needs {len(arm.joint_names)} joint values for {arm.name} "
                         f"({', '.join(arm.joint_names)}), got {len(args.angles)}")
    q = [math.radians(v) if revolute else v for v, revolute in zip(args.angles, arm.revolute)]
    for value, name in zip(args.angles, arm.joint_names):
        if not math.isfinite(value):
            raise UsageError(f"joint {name}: {value} is not a finite number")
    pose = arm.fk(q)
    tip_name = arm.tips[0] if args.tip is None else args.tip
    if tip_name not in pose.tips:
        raise UsageError(f"--tip: arm {arm.name!r} has no end effector or link {tip_name!r}",
                         hint="its end effectors: " + ", ".join(arm.tips))
    outside = [name for value, (lo, hi), name in zip(q, arm.limits_rad, arm.joint_names)
               if not lo <= value <= hi]
    if args.json:
        out = {"tip": _vec(pose.tips[tip_name]), "tip_name": tip_name,
               "joints": {n: _vec(p) for n, p in pose.joints.items()},
               "tips": {n: _vec(p) for n, p in pose.tips.items()}, "units": arm.units,
               "outside_limits": outside}
        print(json_text(out))
        return 0
    angles = ", ".join(f"{n}={v:g}{'°' if r else ' ' + arm.units}"
                       for n, v, r in zip(arm.joint_names, args.angles, arm.revolute))
    print(f"{arm.name} at {angles}")
    width = max(len(n) for n in (*arm.joint_names, *arm.tips))
    for name, point in sorted(pose.tips.items(), key=lambda item: item[0] != tip_name):
        what = "tip" if name == tip_name else "end effector" if arm.spec.urdf is None else "link"
        print(f"  {name:<{width}}  {fmt_point(point, 4)} {arm.units}   ({what})")
    for name, point in pose.joints.items():
        print(f"  {name:<{width}}  {fmt_point(point, 4)} {arm.units}")
    if outside:
        print(f"note: outside the joint limits: {', '.join(outside)}")
    return 0


# -- ik ----------------------------------------------------------------------------------------

def _start_rad(arm, args):
    if args.start is None:
        return None
    values = args.start
    if len(values) == len(arm.joint_names):
        flags = arm.revolute
    else:
        chain = arm.chain(args.tip)
        if len(values) != chain.size:
            raise UsageError(f"--start needs {chain.size} values in degrees "
                             f"({', '.join(chain.joint_names)}), got {len(values)}")
        flags = chain.revolute
    return [math.radians(v) if revolute else v for v, revolute in zip(values, flags)]


def _options(arm, args) -> dict:
    if args.max_iter is not None and args.max_iter < 1:
        raise UsageError(f"--max-iter must be at least 1, not {args.max_iter}")
    return {"tip": args.tip, "start_rad": _start_rad(arm, args), "solver": args.solver,
            "tol": args.tol, "max_iter": args.max_iter, "gain": args.gain,
            "keep_path": args.path, **pose_options(args)}


def _solve_one(arm, target, args, options):
    """(result, error): the solve, or for an out-of-reach target with --json or
    --best-effort the closest pose plus the UnreachableError (None otherwise)."""
    from ..kinematics import solve

    try:
        return solve(arm, target, best_effort=args.best_effort, **options), None
    except UnreachableError as error:
        if not (args.json or args.from_file):
            raise
        return solve(arm, target, best_effort=True, **options), error


def _as_json(result, error, args) -> str:
    out = result.as_dict(path=args.path)
    if error is not None:
        out["reachable"] = False
        out["nearest"] = list(error.nearest)
        if getattr(error, "nearest_approach", None) is not None:
            out["nearest_approach"] = list(error.nearest_approach)
        if getattr(error, "nearest_orientation", None) is not None:
            out["nearest_orientation"] = list(error.nearest_orientation)
        out["message"] = error_text(error)
    return json_text(out)


def _print_text(arm, result) -> None:
    units = arm.units
    reached = "reached" if result.converged else "did NOT reach"
    print(f"{result.tip_name} {reached} {fmt_point(result.target)}: error {result.error:.3g} "
          f"{units} (tolerance {result.tolerance:g})")
    print(f"solver {result.solver}: {result.message}")
    width = max(len(n) for n in result.joint_names)
    for name, value, revolute in zip(result.joint_names, result.angles_deg, result.revolute):
        unit = "°" if revolute else f" {units}"
        print(f"  {name:<{width}}  {_fixed(value, 3):>9}{unit}")
    print(f"tip at {fmt_point(result.tip_position, 4)} {units}")
    if result.approach_goal is not None:
        print(f"tool axis {fmt_point(result.approach, 4)}: {result.approach_error_deg:.3g}° "
              f"from the goal {fmt_point(result.approach_goal, 4)}")
    if result.roll_deg is not None:
        print(f"roll {result.roll_deg:.3g}°")
    if result.orientation_goal is not None:
        print(f"orientation {fmt_point(result.orientation, 4)}: "
              f"{result.orientation_error_deg:.3g}° from the goal "
              f"{fmt_point(result.orientation_goal, 4)} (quaternions w, x, y, z; met: "
              f"{', '.join(result.met or ()) or 'neither'})")


def run_ik(args) -> int:
    arm = _load(args)
    options = _options(arm, args)
    if args.from_file:
        if args.target:
            raise UsageError("give either X Y Z or --from-file, not both")
        return _run_file(arm, Path(args.from_file), args, options)
    if len(args.target) != 3:
        raise UsageError(f"ik needs a target X Y Z (three numbers), got {len(args.target)}"
                         + ("" if args.target else "; or use --from-file FILE"))
    result, error = _solve_one(arm, args.target, args, options)
    if args.json:
        print(_as_json(result, error, args))
    else:
        if error is None and not result.converged and args.best_effort:
            print("out of reach: best effort")
        _print_text(arm, result)
    if error is not None:
        print(error_lines(error), file=sys.stderr)
        return error.exit_code
    return 0 if result.converged else EXIT_NOT_REACHED


#: The most targets one --from-file may hold (each is solved in turn).
MAX_TARGETS = 100_000


def _read_targets(path: Path) -> list[tuple[float, ...]]:
    from ..fileio import read_stream_text, read_text

    if str(path) != "-" and not path.exists():
        raise ConfigError("targets file not found", path=path)
    text = read_stream_text(sys.stdin) if str(path) == "-" else read_text(path)
    targets: list[tuple[float, ...]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        parts = [p for p in line.replace(",", " ").split() if p]
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise ConfigError(f"expected 'x,y,z' (three finite numbers), got "
                              f"'{shown(line, QUOTE_LIMIT)}'",
                              path=path, field=f"line {number}")
        if len(targets) == MAX_TARGETS:
            raise ConfigError(f"more than {MAX_TARGETS} targets: give them in several files",
                              path=path, field=f"line {number}")
        targets.append(values)
    if not targets:
        raise ConfigError("no targets in the file (one 'x,y,z' per line)", path=path)
    return targets


def _run_file(arm, path: Path, args, options) -> int:
    targets = _read_targets(path)
    failures = 0
    for target in targets:
        result, error = _solve_one(arm, target, args, options)
        if error is not None or not result.converged:
            failures += 1
        if args.json:
            print(_as_json(result, error, args), flush=True)
            continue
        angles = " ".join(f"{_fixed(v, 3):>8}" for v in result.angles_deg)
        status = ("out of reach" if error is not None
                  else "converged" if result.converged else "NOT converged")
        print(f"{fmt_point(target)} -> [{angles}]  error {result.error:.3g}  "
              f"{result.solver}, {result.iterations} it, {result.tip_name}  {status}",
              flush=True)
    if failures:
        print(f"servokin: {failures} of {len(targets)} targets not reached", file=sys.stderr)
        return EXIT_NOT_REACHED
    return 0
