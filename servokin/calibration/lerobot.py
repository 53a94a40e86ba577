"""LeRobot calibration files (JSON, one object per motor name: ``id``, ``drive_mode``,
``homing_offset``, ``range_min``, ``range_max``) are read and written by :func:`parse_lerobot`
and :func:`lerobot_json`. Their angles are LeRobot's own (``lerobot.motors.motors_bus``,
``MotorsBus._normalize``): a body joint in its ``DEGREES`` mode reads
``(tick - mid) * 360 / (resolution - 1)`` with ``mid = (range_min + range_max) / 2``, whatever
``drive_mode`` says (LeRobot does not apply it in that mode); the gripper in its ``RANGE_0_100``
mode reads ``(tick - range_min) / (range_max - range_min) * 100`` (``100 -`` that when
``drive_mode`` is 1 on Feetech, whose bus applies the drive mode; Dynamixel's does not). Both
are linear in the tick, so they are a ``zero_tick``, a ``direction`` and a ``ticks_per_deg``
here: ``mid``, +1 and 4095/360 = 11.375 for the degrees, the closed end and 1/100 of the range
for the percent. Readings outside the range are not clamped here (LeRobot clamps its 0..100);
a commanded value is rounded to the nearest tick (LeRobot truncates).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

from .. import servos
from ..errors import ConfigError
from ..fileio import atomic_write_text, read_text
from ..resources import resolve
from . import LEROBOT_GRIPPER, Calibration, JointCalibration, _number
LEROBOT_KEYS = ("id", "drive_mode", "homing_offset", "range_min", "range_max")


def lerobot_ticks_per_deg(spec: servos.ModelSpec) -> float:
    """LeRobot's degrees: ``resolution - 1`` ticks per 360° (4095/360 = 11.375 for a 4096-tick
    servo), where the servo itself has ``resolution`` per turn."""
    return (spec.ticks_per_rev - 1) / 360.0


def is_lerobot_file(path: str | Path) -> bool:
    """Whether ``path`` names a LeRobot calibration (JSON) rather than servokin's TOML."""
    return Path(path).suffix.lower() == ".json"


def lerobot_joint(name: str, entry: Mapping, *, model: str, protocol: str,
                  percent: bool) -> JointCalibration:
    """One motor of a LeRobot file as a joint; ``percent``: LeRobot's 0..100 for it (the
    gripper), else its degrees. Raises ValueError naming the bad value."""
    missing = [key for key in LEROBOT_KEYS if key not in entry]
    if missing:
        raise ValueError(f"missing {', '.join(missing)}")
    for key in LEROBOT_KEYS:
        value = entry[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{key} must be an integer, not {value!r}")
    low, high = entry["range_min"], entry["range_max"]
    drive_mode = entry["drive_mode"]
    common = dict(joint=name, servo_id=entry["id"], model=model, min_tick=low, max_tick=high,
                  homing_offset=entry["homing_offset"], drive_mode=drive_mode)
    if percent:
        # Feetech's bus applies drive_mode (100 - the percent); Dynamixel's does not.
        reversed_ = bool(drive_mode) and protocol == "feetech"
        return JointCalibration(zero_tick=high if reversed_ else low,
                                direction=-1 if reversed_ else 1, unit="percent", **common)
    spec = servos.model(model)
    return JointCalibration(zero_tick=(low + high) / 2, direction=1,
                            scale_ticks=lerobot_ticks_per_deg(spec), **common)


def parse_lerobot(data: Mapping, template: Calibration, *, path: str | None = None,
                  percent_joints: Sequence[str] = ()) -> Calibration:
    """A :class:`Calibration` from a parsed LeRobot calibration file.

    LeRobot's file holds no servo models, protocol or baud rate: they come from ``template``
    (the arm's own calibration), joint by joint name. The joint named ``gripper`` and those
    in ``percent_joints`` (or whose template joint is a percent joint) get LeRobot's 0..100;
    every other its degrees. Joints are in the order of the file.
    """
    if not isinstance(data, Mapping) or not data:
        raise ConfigError("a LeRobot calibration holds one object per motor name "
                          "(id, drive_mode, homing_offset, range_min, range_max)", path=path)
    known = {j.joint: j for j in template.joints}
    unknown = [name for name in data if name not in known]
    if unknown:
        raise ConfigError(f"motor(s) {', '.join(unknown)} are not joints of the arm's "
                          f"calibration ({', '.join(known)})", path=path, field=unknown[0])
    joints = []
    for name, entry in data.items():
        if not isinstance(entry, Mapping):
            raise ConfigError("must be an object", path=path, field=name)
        like = known[name]
        percent = (name == LEROBOT_GRIPPER or name in percent_joints
                   or like.unit == "percent")
        try:
            joint = lerobot_joint(name, entry, model=like.model, protocol=template.protocol,
                                  percent=percent)
            # LeRobot's file has one motor per name: a second servo comes from the template
            joints.append(replace(joint, secondary=like.secondary) if like.secondary else joint)
        except ValueError as error:
            raise ConfigError(str(error), path=path, field=name) from None
    try:
        return Calibration(joints=tuple(joints), protocol=template.protocol, baud=template.baud,
                           arm=template.arm, path=path)
    except ValueError as error:
        raise ConfigError(str(error), path=path) from None


def read_lerobot(file: Path) -> dict:
    """The parsed JSON of a LeRobot calibration file; errors name the file."""
    import json

    def no_repeats(pairs):
        # json.loads keeps the last of two equal keys: a motor given twice is a mistake to
        # name, not one of the two to take silently
        seen: dict = {}
        for key, value in pairs:
            if key in seen:
                raise ConfigError(f"{key!r} is given twice", path=file, field=key,
                                  hint="keep one entry per motor")
            seen[key] = value
        return seen

    text = read_text(Path(file))         # bounded; a byte-order mark dropped
    try:
        return json.loads(text, object_pairs_hook=no_repeats)
    except json.JSONDecodeError as error:
        raise ConfigError(f"not valid JSON ({error})", path=file) from None


def load_lerobot(path: str | Path, template: Calibration, arm=None) -> Calibration:
    """Read a LeRobot calibration file (models, protocol and baud from ``template``); with
    ``arm``, bound to the arm as :func:`load_calibration` does, its tool joints (``tools``)
    in LeRobot's 0..100."""
    file = resolve(path, what="calibration file")
    calibration = parse_lerobot(read_lerobot(file), template, path=str(file),
                                percent_joints=tuple(getattr(arm, "tools", ()) or ()))
    return calibration.bind(arm) if arm is not None else calibration


@dataclass(frozen=True)
class LerobotExport:
    """A calibration as a LeRobot file: ``data`` (motor name -> the five fields) and, per
    joint, how LeRobot's angles for it will differ from servokin's (empty: they are the
    same)."""

    data: dict
    differences: dict[str, str]


def lerobot_json(calibration: Calibration,
                 homing_offsets: Mapping[int, int] | None = None) -> LerobotExport:
    """The LeRobot file for ``calibration``. A joint without a ``homing_offset`` takes the
    one in ``homing_offsets`` (by servo id: what the servo's register holds, read by the
    caller); without either it is an error. Joints whose zero, direction or scale LeRobot
    cannot express are written anyway (their range is what LeRobot needs to drive them
    safely) and named in ``differences``."""
    data: dict[str, dict] = {}
    differences: dict[str, str] = {}
    for j in calibration.joints:
        offset = j.homing_offset
        if offset is None and homing_offsets is not None:
            offset = homing_offsets.get(j.servo_id)
        if offset is None:
            raise ConfigError(f"joint {j.joint}: the homing offset of servo {j.servo_id} is not "
                              "known (the file has none and it was not read from the servo)",
                              path=calibration.path, field=f"joints.{j.joint}")
        percent = j.joint == LEROBOT_GRIPPER or j.unit == "percent"
        drive_mode = j.drive_mode if j.drive_mode is not None else 0
        notes = []
        if percent:
            if j.unit != "percent":
                notes.append("LeRobot reads it in 0..100 of its range, servokin in degrees")
            elif calibration.protocol == "feetech":
                drive_mode = 0 if j.direction == 1 else 1
                end = j.min_tick if j.direction == 1 else j.max_tick
                if j.zero_tick != end:
                    notes.append(f"its 0 is at tick {_number(j.zero_tick)}, LeRobot's at "
                                 f"{end}")
            elif j.direction != 1 or j.zero_tick != j.min_tick:
                notes.append("LeRobot's 0 % is range_min (Dynamixel ignores drive_mode)")
        else:
            mid = (j.min_tick + j.max_tick) / 2
            if j.zero_tick != mid:
                notes.append(f"zero at tick {_number(j.zero_tick)}, LeRobot's at the middle of "
                             f"the range ({_number(mid)}): LeRobot's angle is servokin's "
                             f"{j.direction * (j.zero_tick - mid) / j.ticks_per_deg:+.2f}°")
            if j.direction != 1:
                notes.append("turns the other way (direction -1): LeRobot's degrees ignore "
                             "drive_mode")
            scale = lerobot_ticks_per_deg(j.spec)
            if abs(j.ticks_per_deg - scale) > 1e-12 and j.direction == 1:
                gap = abs(1 / j.ticks_per_deg - 1 / scale) * max(abs(j.min_tick - mid),
                                                                 abs(j.max_tick - mid))
                if gap >= 0.01:
                    notes.append(f"{j.ticks_per_deg:g} ticks per degree, LeRobot's {scale:g}: "
                                 f"up to {gap:.2f}° apart at the ends of the range")
        if j.secondary is not None:
            notes.append(f"its second servo (id {j.secondary.servo_id}) is not in LeRobot's "
                         "file, which has one motor per name")
        if notes:
            differences[j.joint] = "; ".join(notes)
        data[j.joint] = {"id": j.servo_id, "drive_mode": drive_mode, "homing_offset": offset,
                         "range_min": j.min_tick, "range_max": j.max_tick}
    return LerobotExport(data=data, differences=differences)


def save_lerobot(calibration: Calibration, path: str | Path,
                 homing_offsets: Mapping[int, int] | None = None) -> LerobotExport:
    """Write ``calibration`` as a LeRobot file, atomically (as LeRobot writes it: indented
    JSON); returns what was written."""
    import json

    export = lerobot_json(calibration, homing_offsets)
    atomic_write_text(Path(path), json.dumps(export.data, indent=4) + "\n")
    return export
