"""The error tree. Every failure a user can meet is one of these; the CLI prints it as one line
(no traceback) and exits with the error's ``exit_code``.

    ServokinError                    root; exit code 3 unless a subclass says otherwise
    ├── UsageError                   a command-line value is wrong                 (exit 2)
    ├── ConfigError                  an arm, calibration or pose file is wrong:
    │                                names the file and the field                  (exit 2)
    ├── KinematicsError
    │   ├── InvalidTargetError       NaN, inf or a wrong number of coordinates     (exit 2)
    │   └── UnreachableError         outside the workspace or the joint limits;
    │                                carries the nearest reachable point           (exit 1)
    ├── BusError                     anything between the computer and the servos  (exit 3)
    │   ├── PortError                the port cannot be opened, or vanished
    │   │   └── PortURLError         --port is a malformed URL (also a UsageError: exit 2)
    │   ├── CommunicationError       a transaction failed after its retries: names the servo
    │   │   │                        id, the port, the instruction and the cause
    │   │   └── NoReplyError         the servo never answered (with the likely reasons)
    │   ├── ServoHardwareError       a servo reports a hardware fault (overload, heat, ...)
    │   ├── ModelMismatchError       the servo at an id is not the model the calibration names
    │   └── HomingOffsetMismatchError  a servo's Homing_Offset is not the calibration's
    └── SafetyError                  a command was refused because it would be unsafe   (exit 3)

Exit codes: 0 success; 1 the goal was not reached (not converged, unreachable); 2 bad input;
3 hardware, bus or safety trouble; 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_NOT_REACHED = 1
EXIT_BAD_INPUT = 2
EXIT_HARDWARE = 3
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + 15     # SIGTERM, as a shell reports a terminated program


class ServokinError(Exception):
    """Root of every error servokin raises on purpose."""

    exit_code = EXIT_HARDWARE

    def __init__(self, message: str, *, hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self) -> str:
        text = self.message
        if self.hint:
            text = f"{text} (hint: {self.hint})"
        # One line, always: the CLI prints str(error) as a single line.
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
                 hint: str | None = None) -> None:
        self.path = None if path is None else str(path)
        self.field = field
        where = ": ".join(part for part in (self.path, field) if part)
        super().__init__(f"{where}: {message}" if where else message, hint=hint)


class KinematicsError(ServokinError):
    """A kinematics request that cannot be carried out."""

    exit_code = EXIT_BAD_INPUT


class InvalidTargetError(KinematicsError):
    """A target or pose that is not a finite vector of the right size."""


class UnreachableError(KinematicsError):
    """The target is outside the reachable workspace (or the joint limits).

    ``nearest`` is the closest point the arm can reach, ``distance`` how far the target is
    from it, in the arm's units.
    """

    exit_code = EXIT_NOT_REACHED

    def __init__(self, message: str, *, target=None, nearest=None, distance: float | None = None,
                 hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.target = None if target is None else tuple(float(v) for v in target)
        self.nearest = None if nearest is None else tuple(float(v) for v in nearest)
        self.distance = distance


class BusError(ServokinError):
    """Trouble between the computer and the servos."""

    exit_code = EXIT_HARDWARE


class PortError(BusError):
    """The serial port cannot be opened, or it vanished (adapter unplugged)."""

    def __init__(self, message: str, *, port: str | None = None, hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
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
                 cause: str | None = None, hint: str | None = None) -> None:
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
        super().__init__(message, hint=hint)


class NoReplyError(CommunicationError):
    """The servo never answered."""


class ServoHardwareError(BusError):
    """A servo reports a hardware fault; ``faults`` lists them in words."""

    def __init__(self, message: str, *, servo_id: int | None = None,
                 faults: tuple[str, ...] = (), hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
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


class SafetyError(ServokinError):
    """A command was refused because carrying it out would be unsafe."""

    exit_code = EXIT_HARDWARE
