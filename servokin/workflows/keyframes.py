"""Keyframe files (poses in joint space), playing them on an arm controller, and recording
them with the arm moved by hand (:func:`record`).

File format (TOML)::

    arm = "thesis-arm.toml"                   # the arm these poses are for (informational)
    joints = ["shoulder_ud", "shoulder_lr", "elbow"]
    smooth = false                            # optional: pass through keyframes (see below)

    [[keyframes]]
    name = "down"                             # optional label
    pose_deg = [85, 0, 5]                     # one angle per name in `joints`, degrees
    time_s = 1.2                              # optional: the move into this keyframe takes
                                              # at least this long
    hold_s = 0.3                              # optional: stay this long after arriving

``joints`` may list the arm's joints in any order; poses are reordered to the arm's order when
the file is bound to an arm (:meth:`KeyframeFile.for_arm`), and a name the arm does not have
(or a joint of the arm that is missing) is an error naming the file and the field.

Playing (:func:`play`): the controller interpolates each move in joint space so that no joint
goes faster than ``speed_deg_s``; a keyframe's ``time_s`` can only make its move slower, never
faster than that speed. By default the arm arrives at every keyframe (the controller waits
until the servos are there) before going on; ``smooth`` passes through keyframes without
waiting (continuous motion, for recordings taken at a fixed rate), waiting only at holds and
at the very end. Poses outside a joint's range are clamped by the controller (never sent
outside the calibrated range); :func:`out_of_range` lists them beforehand.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

from ..controller import MAX_SPEED_DEG_S, MIN_SPEED_DEG_S, AdapterEvent
from ..controller.replug import wait_for_adapter
from ..arguments import flag, path_like, real_number, shown_value
from ..errors import BusError, ConfigError, InvalidTargetError, PortError, UsageError
from ..calibration import joints_mismatch
from ..fileio import atomic_write_text, read_toml, toml_comment
from ..fileio import toml_string as _toml_string
from ..resources import resolve

_TOP_KEYS = ("arm", "joints", "smooth", "keyframes")
_FRAME_KEYS = ("name", "pose_deg", "time_s", "hold_s")
#: the longest time_s or hold_s a keyframe may ask for (a time_s of 1e308 made the move's
#: step count infinite)
MAX_KEYFRAME_S = 3600.0
# Poses are written with this many decimals: 0.01° is well below one tick (0.088° on X series).
POSE_DECIMALS = 2


@dataclass(frozen=True)
class Keyframe:
    """One pose (degrees, in the order of the file's ``joints``) and its optional timing."""

    pose_deg: tuple[float, ...]
    time_s: float | None = None
    hold_s: float | None = None
    name: str | None = None


@dataclass(frozen=True)
class KeyframeFile:
    """The joint names, the keyframes, and where they came from."""

    joints: tuple[str, ...]
    keyframes: tuple[Keyframe, ...]
    arm: str | None = None
    smooth: bool = False
    path: str | None = None

    def for_arm(self, arm) -> "KeyframeFile":
        """The same keyframes with poses in the arm's joint order; every joint of the arm must
        be named exactly once (ConfigError naming the file and ``joints`` otherwise)."""
        names = tuple(arm.joint_names)
        mismatch = joints_mismatch(self.joints, names)
        if mismatch:
            raise ConfigError(f"joints do not match the arm {getattr(arm, 'name', '')} "
                              f"({', '.join(names)}): " + mismatch,
                              path=self.path, field="joints")
        order = [self.joints.index(n) for n in names]
        frames = tuple(replace(k, pose_deg=tuple(k.pose_deg[i] for i in order))
                       for k in self.keyframes)
        return replace(self, joints=names, keyframes=frames)


# -- reading --------------------------------------------------------------------------------------

def _number(value, *, path, field) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"must be a number, not {value!r}", path=path, field=field)
    if not math.isfinite(value):
        raise ConfigError(f"must be a finite number, not {value!r}", path=path, field=field)
    return float(value)


def parse_keyframes(data: Mapping, *, path: str | None = None) -> KeyframeFile:
    """A :class:`KeyframeFile` from the parsed TOML; every error names the file and field."""
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise ConfigError(f"unknown key(s) {', '.join(unknown)}; expected "
                          + ", ".join(_TOP_KEYS), path=path, field=unknown[0])
    arm = data.get("arm")
    if arm is not None and not isinstance(arm, str):
        raise ConfigError(f"must be a string, not {arm!r}", path=path, field="arm")
    smooth = data.get("smooth", False)
    if not isinstance(smooth, bool):
        raise ConfigError(f"must be true or false, not {smooth!r}", path=path, field="smooth")
    if "joints" not in data:
        raise ConfigError("missing: the list of joint names the poses are for", path=path,
                          field="joints")
    joints = data["joints"]
    if (not isinstance(joints, list) or not joints
            or not all(isinstance(n, str) and n for n in joints)):
        raise ConfigError(f"must be a non-empty list of joint names, not {joints!r}",
                          path=path, field="joints")
    if len(set(joints)) != len(joints):
        twice = sorted({n for n in joints if joints.count(n) > 1})
        raise ConfigError(f"names {', '.join(twice)} more than once", path=path, field="joints")
    if "keyframes" not in data:
        raise ConfigError("missing: add [[keyframes]] tables with pose_deg = [...]", path=path,
                          field="keyframes")
    entries = data["keyframes"]
    if not isinstance(entries, list) or not entries:
        raise ConfigError("needs at least one [[keyframes]] table", path=path,
                          field="keyframes")
    frames = []
    for n, entry in enumerate(entries, start=1):
        where = f"keyframes[{n}]"
        if not isinstance(entry, Mapping):
            raise ConfigError("must be a table", path=path, field=where)
        unknown = sorted(set(entry) - set(_FRAME_KEYS))
        if unknown:
            raise ConfigError(f"unknown key(s) {', '.join(unknown)}; expected "
                              + ", ".join(_FRAME_KEYS), path=path, field=f"{where}.{unknown[0]}")
        if "pose_deg" not in entry:
            raise ConfigError(f"missing: one angle in degrees per joint ({', '.join(joints)})",
                              path=path, field=f"{where}.pose_deg")
        pose = entry["pose_deg"]
        if not isinstance(pose, list) or len(pose) != len(joints):
            size = len(pose) if isinstance(pose, list) else "not a list"
            raise ConfigError(f"must be {len(joints)} angles in degrees (for "
                              f"{', '.join(joints)}), got {size}", path=path,
                              field=f"{where}.pose_deg")
        pose = tuple(_number(v, path=path, field=f"{where}.pose_deg[{i}]")
                     for i, v in enumerate(pose, start=1))
        timing = {}
        for key, minimum_ok in (("time_s", False), ("hold_s", True)):
            if key in entry:
                value = _number(entry[key], path=path, field=f"{where}.{key}")
                if value < 0 or (value == 0 and not minimum_ok):
                    raise ConfigError(f"must be {'0 or more' if minimum_ok else 'above 0'} "
                                      f"seconds, not {value:g}", path=path,
                                      field=f"{where}.{key}")
                if value > MAX_KEYFRAME_S:
                    raise ConfigError(f"must be at most {MAX_KEYFRAME_S:g} seconds (an hour), "
                                      f"not {value:g}", path=path, field=f"{where}.{key}")
                timing[key] = value
        name = entry.get("name")
        if name is not None and not isinstance(name, str):
            raise ConfigError(f"must be a string, not {name!r}", path=path, field=f"{where}.name")
        frames.append(Keyframe(pose_deg=pose, name=name, **timing))
    return KeyframeFile(joints=tuple(joints), keyframes=tuple(frames), arm=arm, smooth=smooth,
                        path=path)


def load_keyframes(path: str | Path, arm=None) -> KeyframeFile:
    """Read and validate a keyframe file (see the module docstring for its format).

    Parameters
    ----------
    path : str or Path
        A user path, or a shipped file's name such as ``walk-cycle.toml``.
    arm : Arm, optional
        Bind the poses to this arm (its joint order; see :meth:`KeyframeFile.for_arm`).

    Returns
    -------
    KeyframeFile
        The poses (degrees) and their timing.

    Raises
    ------
    ConfigError
        The file is missing or malformed, or names joints the arm does not have.
    """
    file = resolve(path, what="keyframe file")
    frames = parse_keyframes(read_toml(file), path=str(file))
    return frames.for_arm(arm) if arm is not None else frames


# -- writing --------------------------------------------------------------------------------------

def _fmt(value: float) -> str:
    text = f"{round(float(value), POSE_DECIMALS):.{POSE_DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def dumps_keyframes(frames: KeyframeFile, *, comment: str | None = None) -> str:
    """The TOML text :func:`save_keyframes` writes (poses rounded to 0.01°)."""
    lines = []
    if comment:
        lines += toml_comment(comment) + [""]
    if frames.arm:
        lines.append(f"arm = {_toml_string(frames.arm)}")
    lines.append("joints = [" + ", ".join(_toml_string(n) for n in frames.joints) + "]")
    if frames.smooth:
        lines.append("smooth = true")
    for frame in frames.keyframes:
        lines += ["", "[[keyframes]]"]
        if frame.name is not None:
            lines.append(f"name = {_toml_string(frame.name)}")
        lines.append("pose_deg = [" + ", ".join(_fmt(a) for a in frame.pose_deg) + "]")
        if frame.time_s is not None:
            lines.append(f"time_s = {round(frame.time_s, 4)!r}")
        if frame.hold_s is not None:
            lines.append(f"hold_s = {round(frame.hold_s, 4)!r}")
    return "\n".join(lines) + "\n"


def save_keyframes(frames: KeyframeFile, path: str | Path, *, comment: str | None = None) -> Path:
    """Write a keyframe file atomically (temporary file, fsync, rename): an interrupted save
    leaves the old file as it was. What is written is parsed back first, so an unreadable
    file is never saved.

    Parameters
    ----------
    frames : KeyframeFile
        The poses to write (rounded to 0.01°), e.g. :meth:`Recorder.keyframe_file`.
    path : str or Path
        Where to write.
    comment : str, optional
        Written at the top as ``#`` lines.

    Returns
    -------
    Path
        The file written.
    """
    if not isinstance(frames, KeyframeFile):
        raise UsageError(f"frames must be a KeyframeFile, not {shown_value(frames)}")
    target = Path(path_like(path, "path"))
    text = dumps_keyframes(frames, comment=comment)
    try:
        parse_keyframes(tomllib.loads(text), path=str(target))
    except tomllib.TOMLDecodeError as error:      # never saved: it could not be read back
        raise ConfigError(f"the keyframes would not read back ({error}); not saved",
                          path=target) from None
    return atomic_write_text(target, text)


# -- playing --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class OutOfRange:
    """A keyframe angle the controller will clamp."""

    keyframe: int            # from 1
    joint: str
    asked_deg: float
    range_deg: tuple[float, float]


def check_in_range(frames: KeyframeFile, calibration) -> None:
    """Refuse (ConfigError naming the file and the first bad field) a file with any angle the
    controller would have to clamp: playing it would not be the motion the file describes."""
    bad = out_of_range(frames, calibration)
    if not bad:
        return
    first = bad[0]
    field = f"keyframes[{first.keyframe}].pose_deg"
    more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
    raise ConfigError(
        f"keyframe {first.keyframe}: {first.joint} {first.asked_deg:g}° is outside the "
        f"angles it may be commanded to, {first.range_deg[0]:.1f}..{first.range_deg[1]:.1f}° "
        f"(its joint limits and calibrated range){more}; nothing moved",
        path=frames.path, field=field,
        hint="edit the pose, or play it on an arm calibrated for it")


def out_of_range(frames: KeyframeFile, calibration) -> list[OutOfRange]:
    """Every angle of ``frames`` (bound to the arm) outside its joint's commandable range
    (joint limits ∩ calibrated range)."""
    found = []
    for n, frame in enumerate(frames.keyframes, start=1):
        for joint, angle in zip(calibration.joints, frame.pose_deg):
            lo, hi = joint.angle_range_deg
            if angle < lo - 1e-9 or angle > hi + 1e-9:
                found.append(OutOfRange(n, joint.joint, angle, (lo, hi)))
    return found


@dataclass(frozen=True)
class PlayedKeyframe:
    """What one keyframe of a play did."""

    loop: int                          # from 1
    index: int                         # keyframe number, from 1
    name: str | None
    requested_deg: tuple[float, ...]
    commanded_deg: tuple[float, ...]   # after clamping and rounding to ticks
    achieved_deg: tuple[float, ...]    # present positions when the move ended
    clamped: tuple[str, ...]
    waited: bool                       # the controller waited for the arm to arrive
    reached: bool                      # arrived (always True when not waited for)
    duration_s: float                  # the move, its time_s padding and its hold
    speed_deg_s: float                 # the top joint speed of this move

    def to_json(self) -> dict:
        return {"type": "keyframe", "loop": self.loop, "keyframe": self.index,
                "name": self.name, "requested_deg": list(self.requested_deg),
                "commanded_deg": [round(a, 4) for a in self.commanded_deg],
                "achieved_deg": [round(a, 4) for a in self.achieved_deg],
                "clamped": list(self.clamped), "waited": self.waited, "reached": self.reached,
                "duration_s": round(self.duration_s, 4),
                "speed_deg_s": round(self.speed_deg_s, 4)}


def play(controller, frames: KeyframeFile, *, speed_deg_s: float, loops: int | None = 1,
         smooth: bool | None = None, recorded_pace: bool = False,
         on_keyframe: Callable[[PlayedKeyframe], None] | None = None) -> list[PlayedKeyframe]:
    """Play keyframes on the arm (see the module docstring for the timing rules). Ctrl-C
    propagates, with the controller left as the last move left it (its ``close`` then holds
    or turns torque off).

    Parameters
    ----------
    controller : ArmController
        A connected arm (:func:`servokin.open_arm`).
    frames : KeyframeFile
        The poses (:func:`load_keyframes`); bound to the controller's arm here if they are
        not yet.
    speed_deg_s : float
        The top joint speed of each move, degrees per second.
    loops : int or None
        How many times to play them; None: until interrupted.
    smooth : bool, optional
        Pass through keyframes without waiting; default: the file's ``smooth``.
    recorded_pace : bool
        A keyframe with a ``time_s`` is reached in that time whatever ``speed_deg_s`` (up to
        the controller's top speed), so a recording plays back at the pace it was taken;
        keyframes without one (the first of a recording) still go at ``speed_deg_s``.
    on_keyframe : callable, optional
        Called with each :class:`PlayedKeyframe` as it is reached.

    Returns
    -------
    list of PlayedKeyframe
        One per keyframe reached, in order.
    """
    if not isinstance(frames, KeyframeFile):
        raise UsageError(f"frames must be a KeyframeFile (load_keyframes reads one), not "
                         f"{shown_value(frames)}")
    speed_deg_s = real_number(speed_deg_s, "speed_deg_s", error=InvalidTargetError)
    if loops is not None and (isinstance(loops, bool) or not isinstance(loops, int)
                              or loops < 1):
        raise UsageError(f"loops must be a whole number from 1, or None, not "
                         f"{shown_value(loops)}")
    if tuple(frames.joints) != tuple(controller.arm.joint_names):
        frames = frames.for_arm(controller.arm)
    smooth = frames.smooth if smooth is None else flag(smooth, "smooth")
    clock = controller.clock
    played: list[PlayedKeyframe] = []
    count = len(frames.keyframes)
    current = tuple(controller.present_deg())
    loop = 0
    while loops is None or loop < loops:
        loop += 1
        for n, frame in enumerate(frames.keyframes, start=1):
            last = loops is not None and loop == loops and n == count
            t0 = clock()
            goal = controller.calibration.clamp_angles(frame.pose_deg)[0]
            delta = max(abs(a - b) for a, b in zip(goal, current))
            speed = speed_deg_s
            if frame.time_s is not None and delta > 0:
                fastest = MAX_SPEED_DEG_S if recorded_pace else speed_deg_s
                # a tiny move over a long time_s: at the slowest speed, then wait out time_s
                speed = max(MIN_SPEED_DEG_S, min(fastest, delta / frame.time_s))
            wait = not smooth or bool(frame.hold_s) or last
            report = controller.move_joints(frame.pose_deg, speed_deg_s=speed, wait=wait)
            current = tuple(report.commanded_deg)
            if frame.time_s is not None:
                left = frame.time_s - (clock() - t0)
                if left > 0:
                    controller.pause(left)
            if frame.hold_s:
                controller.pause(frame.hold_s)
            record = PlayedKeyframe(
                loop=loop, index=n, name=frame.name, requested_deg=tuple(frame.pose_deg),
                commanded_deg=tuple(report.commanded_deg),
                achieved_deg=tuple(report.achieved_deg), clamped=tuple(report.clamped),
                waited=wait, reached=report.reached, duration_s=clock() - t0,
                speed_deg_s=speed)
            played.append(record)
            if on_keyframe is not None:
                on_keyframe(record)
    return played


def planned_duration_s(frames: KeyframeFile, start_deg: Sequence[float], speed_deg_s: float) -> float:
    """A lower bound of one pass's duration (moves at the speed, time_s and holds), for
    deciding whether a play is long enough for a progress bar."""
    total = 0.0
    current = tuple(start_deg)
    for frame in frames.keyframes:
        delta = max(abs(a - b) for a, b in zip(frame.pose_deg, current))
        move = delta / speed_deg_s
        total += max(move, frame.time_s or 0.0) + (frame.hold_s or 0.0)
        current = frame.pose_deg
    return total


# -- recording ------------------------------------------------------------------------------------

#: what typed on a line ends a recording by Enter
QUIT_WORDS = ("q", "quit", "stop")


class Recorder:
    """Captures the controller's present pose as keyframes (the arm moved by hand, torque off).

    :meth:`on_enter` captures one keyframe per line from ``next_line``; :meth:`at_rate` samples
    continuously. Both stop at Ctrl-C by letting ``KeyboardInterrupt`` through: ``frames``
    keeps everything captured until then, so the caller can still save it
    (:meth:`keyframe_file`, then :func:`save_keyframes`).

    Parameters
    ----------
    controller : ArmController
        A connected arm (:func:`servokin.open_arm`), its torque off (``disable()``) so that
        a hand can move it.
    """

    def __init__(self, controller) -> None:
        self.controller = controller
        self.frames: list[Keyframe] = []
        self.timed = False
        self._last_time: float | None = None

    def capture(self, *, timed: bool = False) -> Keyframe:
        """One keyframe from the present positions; with ``timed``, its ``time_s`` is the time
        since the previous capture (none for the first)."""
        now = self.controller.clock()
        pose = tuple(round(a, POSE_DECIMALS) for a in self.controller.present_deg())
        time_s = None
        if timed and self._last_time is not None:
            time_s = max(round(now - self._last_time, 4), 1e-4)
        self._last_time = now
        frame = Keyframe(pose_deg=pose, time_s=time_s)
        self.frames.append(frame)
        return frame

    def on_enter(self, next_line: Callable[[], str | None],
                 on_capture: Callable[[int, Keyframe], None] | None = None, *,
                 before_capture: Callable[[], None] | None = None) -> None:
        """One keyframe per empty line; ``q`` (or the end of input) stops. ``before_capture``
        runs right before each capture (a simulated hand moves the arm there)."""
        while True:
            line = next_line()
            if line is None or line.strip().lower() in QUIT_WORDS:
                return
            if before_capture is not None:
                before_capture()
            frame = self.capture()
            if on_capture is not None:
                on_capture(len(self.frames), frame)

    def at_rate(self, rate_hz: float, *, stop: Callable[[], bool] = lambda: False,
                duration_s: float | None = None,
                on_capture: Callable[[int, Keyframe], None] | None = None,
                before_capture: Callable[[], None] | None = None) -> None:
        """Capture ``rate_hz`` keyframes per second until ``stop()`` is true or ``duration_s``
        has passed (each with its ``time_s``, so playing reproduces the pace);
        ``before_capture`` runs right before each capture."""
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate must be a positive number of Hz, not {rate_hz!r}")
        self.timed = True
        clock, sleep = self.controller.clock, self.controller.sleep
        period = 1.0 / rate_hz
        start = clock()
        next_time = start
        while True:
            if before_capture is not None:
                before_capture()
            frame = self.capture(timed=True)
            if on_capture is not None:
                on_capture(len(self.frames), frame)
            next_time += period
            if duration_s is not None and next_time - start > duration_s + 1e-9:
                return
            if stop():
                return
            pause = next_time - clock()
            if pause > 0:
                sleep(pause)

    def keyframe_file(self, *, arm: str | None = None) -> KeyframeFile:
        return KeyframeFile(joints=tuple(self.controller.arm.joint_names),
                            keyframes=tuple(self.frames), arm=arm, smooth=self.timed)


# -- a whole recording ----------------------------------------------------------------------------

#: with a simulated hand and one keyframe per line: how far along its swing the hand moves
#: before each capture, seconds of its motion
HAND_STEP_S = 0.5


@dataclass
class Recording:
    """What :func:`record` captured and how it ended.

    Parameters
    ----------
    recorder : Recorder
        The keyframes captured (``recorder.frames``; :meth:`Recorder.keyframe_file`).
    interrupted : bool
        Ctrl-C (or SIGTERM) ended it; what was captured until then is kept.
    failure : BusError, optional
        The bus failed (the adapter did not come back, a servo stopped answering); what was
        captured until then is kept.
    away_s : list of float
        How long the adapter was away, each time it came back (nothing was captured then).
    """

    recorder: Recorder
    interrupted: bool = False
    failure: BusError | None = None
    away_s: list[float] = field(default_factory=list)

    @property
    def frames(self) -> list[Keyframe]:
        return self.recorder.frames


def record(controller, *, rate_hz: float | None = None, duration_s: float | None = None,
           next_line: Callable[[], str | None] | None = None,
           stop: Callable[[], bool] = lambda: False,
           keep_waiting: Callable[[], bool] | None = None, hand=None,
           on_start: Callable[[], None] | None = None,
           on_capture: Callable[[int, Keyframe], None] | None = None,
           on_event: Callable[[AdapterEvent], None] | None = None) -> Recording:
    """Record keyframes while the arm is moved by hand: torque goes off, then one keyframe
    per line of input, or ``rate_hz`` keyframes per second until ``stop()`` or
    ``duration_s``. An adapter pulled out is waited for and the recording goes on once it is
    back, torque still off; nothing is captured meanwhile (with ``rate_hz``, the next
    keyframe's ``time_s`` spans the gap). Ctrl-C and a bus failure while capturing end the
    recording and keep what was captured.

    Parameters
    ----------
    controller : ArmController
        Connected; its clock paces the sampling. It is left open (torque off).
    rate_hz : float, optional
        Sample continuously at this rate (default: one keyframe per line).
    duration_s : float, optional
        With ``rate_hz``: stop after this long, seconds, the waiting for an adapter included.
    next_line : callable, optional
        Without ``rate_hz``: the next line typed (None at the end of the input); an empty
        line captures, one of :data:`QUIT_WORDS` or the end stops.
    stop : callable
        With ``rate_hz``: asked after each capture; True stops.
    keep_waiting : callable, optional
        Asked while an adapter is waited for; False gives up (default: ``not stop()``).
    hand : SimulatedHand, optional
        On a simulated arm, the hand that swings it (at its own pace per line, with the
        clock at a rate).
    on_start : callable, optional
        Called once torque is off, before anything moves.
    on_capture : callable, optional
        Given (number from 1, keyframe) for each capture.
    on_event : callable, optional
        Given each :class:`~servokin.controller.AdapterEvent` of an adapter waited for.

    Returns
    -------
    Recording
    """
    recorder = Recorder(controller)
    recording = Recording(recorder)
    waiting = keep_waiting or (lambda: not stop())
    clock = controller.clock

    def replugged(error: PortError, timeout_s: float | None = None) -> None:
        gone_at = clock()
        wait_for_adapter(controller, error, timeout_s=timeout_s, keep_waiting=waiting,
                         on_event=on_event)
        # Recording is by hand: torque stays off whatever the servos came back with.
        controller.disable()
        recording.away_s.append(clock() - gone_at)

    controller.disable()
    if on_start is not None:
        on_start()
    if hand is not None:
        hand.glide(hand.swing_ticks(0.0))         # to where its swing starts, at its pace
    try:
        if rate_hz is None:
            _record_by_line(recorder, next_line or (lambda: None), on_capture, hand,
                            replugged)
        else:
            _record_at_rate(recorder, rate_hz, duration_s, stop, on_capture, hand, replugged)
    except KeyboardInterrupt:
        recording.interrupted = True
    except BusError as error:  # the adapter did not come back, a servo stopped answering
        recording.failure = error
    return recording


def _record_by_line(recorder: Recorder, next_line, on_capture, hand, replugged) -> None:
    step = [0.0]

    def hand_moves() -> None:
        step[0] += HAND_STEP_S
        hand.glide(hand.swing_ticks(step[0]))

    while True:
        try:
            recorder.on_enter(next_line, on_capture,
                              before_capture=hand_moves if hand is not None else None)
            return
        except PortError as error:
            replugged(error)


def _record_at_rate(recorder: Recorder, rate_hz: float, duration_s: float | None, stop,
                    on_capture, hand, replugged) -> None:
    clock = recorder.controller.clock
    t0 = clock()

    def hand_follows() -> None:
        hand.put(hand.swing_ticks(clock() - t0))

    def left_s() -> float | None:
        return None if duration_s is None else duration_s - (clock() - t0)

    while True:
        try:
            # After a replug, sampling starts again at once; the first sample's time_s spans
            # the gap (nothing is sampled while the adapter is away).
            recorder.at_rate(rate_hz, stop=stop, duration_s=left_s(), on_capture=on_capture,
                             before_capture=hand_follows if hand is not None else None)
            return
        except PortError as error:
            replugged(error, left_s())
            left = left_s()
            if left is not None and left <= 0:
                return
