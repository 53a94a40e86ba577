"""The error tree. Every failure a user can meet is one of these; the CLI prints it as one line
(no traceback) and exits with the error's ``exit_code``.

    ServokinError                    root; exit code 3 unless a subclass says otherwise
    ├── UsageError                   a command-line value is wrong                 (exit 2)
    ├── ConfigError                  an arm, calibration or pose file is wrong:
    │                                names the file and the field                  (exit 2)
    ├── KinematicsError
    │   ├── InvalidTargetError       NaN, inf or a wrong number of coordinates     (exit 2)
    │   └── UnreachableError         outside the workspace or the joint limits;
    │       │                        carries the nearest reachable point           (exit 1)
    │       └── OverloadError        a servo would hold more than it safely can: names
    │                                the joint, the torque needed and the servo's  (exit 1)
    ├── BusError                     anything between the computer and the servos  (exit 3)
    │   ├── PortError                the port cannot be opened, or vanished
    │   │   └── PortURLError         --port is a malformed URL (also a UsageError: exit 2)
    │   ├── CommunicationError       a transaction failed after its retries: names the servo
    │   │   │                        id, the port, the instruction and the cause
    │   │   ├── NoReplyError         the servo never answered (with the likely reasons)
    │   │   │   └── ServoSilentError a servo gave no good reply for longer than the
    │   │   │                        controller's patience (a move or stream gave up)
    │   │   └── RefusedError         the servo answered with an error: not carried out
    │   ├── PortBusyError            the port is in use by another process (names it)
    │   ├── ServoHardwareError       a servo reports a hardware fault (overload, heat, ...)
    │   ├── ModelMismatchError       the servo at an id is not the model the calibration names
    │   ├── HomingOffsetMismatchError  a servo's Homing_Offset is not the calibration's
    │   ├── ServoSettingsError       a servo's settings do not fit the calibration (operating
    │   │                            mode, drive mode, status return level)
    │   └── GoalNotHeldError         goals sent do not take, and why (a tripped watchdog,
    │                                torque off, a refused goal)
    └── SafetyError                  a command was refused because it would be unsafe   (exit 3)

Errors state facts: the servo id, port, instruction, cause, file and field they concern, and a
``hint`` in plain words. What servokin itself could do about it (find a servo at any rate,
reboot it, set it up) is a :class:`Remedy` among ``remedies``, never a command line: the
command line names its commands there.

Exit codes: 0 success; 1 the goal was not reached (not converged, unreachable); 2 bad input;
3 hardware, bus or safety trouble; 129 hung up (SIGHUP: the terminal closed); 130
interrupted (Ctrl-C); 131 quit (SIGQUIT); 138 emergency stop (another servokin asked for
it: the torque went off); 143 terminated (SIGTERM). After a signal the arm is left in its
defined state first (:mod:`servokin.controller.signals`).
"""

from __future__ import annotations

from dataclasses import dataclass

EXIT_OK = 0
EXIT_NOT_REACHED = 1
EXIT_BAD_INPUT = 2
EXIT_HARDWARE = 3
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + 15     # SIGTERM, as a shell reports a terminated program
EXIT_HANGUP = 128 + 1          # SIGHUP: the terminal closed, an SSH session dropped
EXIT_QUIT = 128 + 3            # SIGQUIT (Ctrl-\)
EXIT_EMERGENCY_STOP = 128 + 10  # SIGUSR1 (Linux's number), servokin's e-stop signal


@dataclass(frozen=True)
class Remedy:
    """Something servokin can do about a problem, as facts.

    ``action`` is one of :data:`REMEDY_ACTIONS`; ``words`` is how the hint says it (a
    phrase of the hint, which the command line replaces with the command that does it);
    ``joint`` and ``servo_id`` name what it concerns, ``register`` and ``value`` what to
    write there, ``choices`` what there is to choose among (file names).
    """

    action: str
    words: str
    joint: str | None = None
    servo_id: int | None = None
    register: str | None = None
    value: int | None = None
    choices: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.action not in REMEDY_ACTIONS:
            raise ValueError(f"unknown remedy {self.action!r}; one of "
                             + ", ".join(REMEDY_ACTIONS))


#: What a remedy can be: find a servo at any id, rate and protocol; reboot a servo to clear
#: its error; set up a servo (id and rate); check the whole arm; list the serial ports, or
#: wait for one to appear; search every id; move slower; save the plot as an image; name the
#: calibration file; choose the solver; write a value to a register of the servo; draw the
#: walk offscreen and save it.
REMEDY_ACTIONS = ("find_servo", "reboot", "set_up", "check_arm", "list_ports", "wait_for_port",
                  "full_scan", "slower", "save_plot", "choose_calibration", "choose_arm",
                  "choose_solver", "write_register", "walk_offscreen")


class ServokinError(Exception):
    """Root of every error servokin raises on purpose; ``str(error)`` is one line, the
    message and the hint.

    Parameters
    ----------
    message : str
        What went wrong, as a fact (``exit_code`` says which kind: 1, 2 or 3).
    hint : str, optional
        What to do about it.
    remedies : tuple of Remedy
        The actions the hint names, for a front end to turn into its own words (the command
        line names its commands).
    """

    exit_code = EXIT_HARDWARE

    def __init__(self, message: str, *, hint: str | None = None,
                 remedies: tuple[Remedy, ...] = ()) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint
        self.remedies = tuple(remedies)

    def __str__(self) -> str:
        return self.line()

    def line(self, hint: str | None = None) -> str:
        """The message and the hint (this one instead of ``self.hint`` when given), as one
        line: the CLI prints an error as a single line."""
        text = self.message
        hint = self.hint if hint is None else hint
        if hint:
            text = f"{text} (hint: {hint})"
        return " ".join(text.split())


class UsageError(ServokinError):
    """A command-line value is wrong."""

    exit_code = EXIT_BAD_INPUT


class ConfigError(ServokinError):
    """An arm description, calibration or keyframe file is wrong.

    ``path`` is the file and ``field`` the dotted name of the offending entry
    (``joints.elbow.limits_deg``), so the message says exactly what to fix.
    """

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, path: object = None, field: str | None = None,
                 hint: str | None = None, remedies: tuple[Remedy, ...] = ()) -> None:
        self.path = None if path is None else str(path)
        self.field = field
        where = ": ".join(part for part in (self.path, field) if part)
        super().__init__(f"{where}: {message}" if where else message, hint=hint,
                         remedies=remedies)


class KinematicsError(ServokinError):
    """A kinematics request that cannot be carried out."""

    exit_code = EXIT_BAD_INPUT


class InvalidTargetError(KinematicsError):
    """A target or pose that is not a finite vector of the right size."""


class UnreachableError(KinematicsError):
    """The target is outside the reachable workspace (or the joint limits).

    ``nearest`` is the closest point the arm can reach, ``distance`` how far the target is
    from it, in the arm's units. For a pose goal whose direction cannot be taken there,
    ``nearest_approach`` is the nearest tool axis found and ``approach_error_deg`` its angle
    from the goal (both None otherwise); for a full orientation that cannot be taken there,
    ``nearest_orientation`` is the nearest found (a quaternion w, x, y, z) and
    ``orientation_error_deg`` its angle from the goal.
    """

    exit_code = EXIT_NOT_REACHED

    def __init__(self, message: str, *, target=None, nearest=None, distance: float | None = None,
                 hint: str | None = None, nearest_approach=None,
                 approach_error_deg: float | None = None, nearest_orientation=None,
                 orientation_error_deg: float | None = None) -> None:
        super().__init__(message, hint=hint)
        self.target = None if target is None else tuple(float(v) for v in target)
        self.nearest = None if nearest is None else tuple(float(v) for v in nearest)
        self.distance = distance
        self.nearest_approach = (None if nearest_approach is None
                                 else tuple(float(v) for v in nearest_approach))
        self.approach_error_deg = approach_error_deg
        self.nearest_orientation = (None if nearest_orientation is None
                                    else tuple(float(v) for v in nearest_orientation))
        self.orientation_error_deg = orientation_error_deg


class OverloadError(UnreachableError):
    """A move refused before anything moved: along it ``joint`` (servo ``servo_id``) would
    have to hold ``torque_nm`` N·m, more than a safe share of its ``stall_nm`` N·m."""

    def __init__(self, message: str, *, joint: str, servo_id: int, torque_nm: float,
                 stall_nm: float, hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.joint = joint
        self.servo_id = servo_id
        self.torque_nm = torque_nm
        self.stall_nm = stall_nm


class BusError(ServokinError):
    """Trouble between the computer and the servos."""

    exit_code = EXIT_HARDWARE


class PortError(BusError):
    """The serial port cannot be opened, or it vanished (adapter unplugged)."""

    def __init__(self, message: str, *, port: str | None = None, hint: str | None = None,
                 remedies: tuple[Remedy, ...] = ()) -> None:
        super().__init__(message, hint=hint, remedies=remedies)
        self.port = port


class PortURLError(PortError, UsageError):
    """``--port`` is no port that could exist: an unknown URL scheme, a bad ``sim://``
    option. A port error (callers catching those still do), but bad input: exit code 2,
    not an adapter to go and check."""

    exit_code = EXIT_BAD_INPUT


class CommunicationError(BusError):
    """A transaction failed after its retries.

    Carries ``servo_id``, ``port``, ``instruction`` (e.g. ``"read Present_Position"``) and
    ``cause`` (e.g. ``"no status packet"``, ``"corrupt reply"``).
    """

    def __init__(self, message: str | None = None, *, servo_id: int | None = None,
                 port: str | None = None, instruction: str | None = None,
                 cause: str | None = None, hint: str | None = None,
                 remedies: tuple[Remedy, ...] = ()) -> None:
        self.servo_id = servo_id
        self.port = port
        self.instruction = instruction
        self.cause = cause
        if message is None:
            who = f"servo {servo_id}" if servo_id is not None else "the bus"
            on = f" on {port}" if port else ""
            what = f" during {instruction}" if instruction else ""
            why = f": {cause}" if cause else ""
            message = f"{who}{on} failed{what}{why}"
        super().__init__(message, hint=hint, remedies=remedies)


class NoReplyError(CommunicationError):
    """The servo never answered."""


class RefusedError(CommunicationError):
    """The servo answered with an error status: the instruction was not carried out (an
    EEPROM write with torque on, a value out of range). Sending it again would not help."""


class ServoSilentError(NoReplyError):
    """Inside a move or a stream, a servo gave no good reply for longer than the
    controller's patience: ``silent_s`` seconds, ``tries`` failed transactions in a row,
    since ``since`` (wall-clock time, seconds since the epoch)."""

    def __init__(self, message: str | None = None, *, silent_s: float = 0.0, tries: int = 0,
                 since: float | None = None, **details) -> None:
        self.silent_s = silent_s
        self.tries = tries
        self.since = since
        super().__init__(message, **details)


class PortBusyError(BusError):
    """The port is in use by another process (``owner``: its pid and command line, where
    the system tells them). Nothing was sent."""

    def __init__(self, message: str, *, port: str | None = None, owner: str | None = None,
                 hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.port = port
        self.owner = owner


class ServoHardwareError(BusError):
    """A servo reports a hardware fault; ``faults`` lists them in words."""

    def __init__(self, message: str, *, servo_id: int | None = None,
                 faults: tuple[str, ...] = (), hint: str | None = None,
                 remedies: tuple[Remedy, ...] = ()) -> None:
        super().__init__(message, hint=hint, remedies=remedies)
        self.servo_id = servo_id
        self.faults = tuple(faults)


class ModelMismatchError(BusError):
    """The servo found at an id is not the model the calibration expects."""


class HomingOffsetMismatchError(BusError):
    """Servos whose Homing_Offset register differs from the calibration's: their ticks mean
    other angles than the file says. ``mismatches`` is ``{joint: (servo_id, expected,
    found)}``."""

    def __init__(self, message: str, *, mismatches: dict, hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.mismatches = dict(mismatches)


class ServoSettingsError(BusError):
    """Servos whose settings change what a tick means or how they answer (operating mode,
    drive mode, status return level), so that the calibration does not fit them.
    ``problems`` is ``{joint: message}``."""

    def __init__(self, message: str, *, problems: dict, hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.problems = dict(problems)


class GoalNotHeldError(BusError):
    """Goals were sent and read back, and servos do not hold them; ``reasons`` is
    ``{servo_id: why}``, in words, as far as the servos tell (a tripped watchdog, torque off,
    a hardware fault, a goal refused as outside the position limits)."""

    def __init__(self, message: str, *, reasons: dict, hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.reasons = dict(reasons)


class SafetyError(ServokinError):
    """A command was refused because carrying it out would be unsafe."""

    exit_code = EXIT_HARDWARE
