"""The calibration wizard's steps, without a terminal.

A person (or, on ``mock://``, a :class:`~servokin.workflows.simulated_hand.SimulatedHand`) moves the arm with
its torque off while the wizard reads the servos:

1. torque off;
2. *zero*: the arm in its zero pose (every joint at angle 0 of the arm description), Enter:
   each joint's ``zero_tick``;
3. *range*: every joint through its whole travel, Enter: the lowest and highest tick seen
   while sampling continuously (``min_tick``, ``max_tick``);
4. *direction*, one joint at a time: turn it the positive way, Enter: whether its ticks grew
   (``direction = 1``) or shrank (``-1``);
5. the new :class:`~servokin.calibration.Calibration`, checked against the arm.

The servo ids, models, protocol and baud rate come from the calibration the controller was
opened with (the *template*); only the four numbers per joint are measured. Nothing is written
here: the caller saves the result (atomically). A refused measurement raises
:class:`CalibrationRefused` saying what was wrong and what to do; Ctrl-C raises
``KeyboardInterrupt`` out of whatever step is running. The caller turns torque off on every
exit.

Everything the wizard says or waits for goes through a :class:`WizardIO`; time comes from the
controller's ``clock`` and ``sleep``, so tests run it in simulated time with a scripted IO.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Protocol

from ..calibration import MIN_RANGE_TICKS, Calibration, JointCalibration
from ..errors import UsageError

SAMPLE_HZ = 50.0            # readings per second during the range step
MIN_MOVE_DEG = 2.0          # the direction step needs at least this much movement
DIRECTION_TRIES = 3         # prompts per joint before the direction step gives up


class CalibrationRefused(UsageError):
    """A measurement the wizard will not turn into a calibration (exit code 2)."""


@dataclass(frozen=True)
class Step:
    """What the wizard asks for next: ``kind`` is ``"zero"``, ``"range"`` or ``"direction"``
    (then ``joint`` names the joint); ``text`` is the instruction for a person."""

    kind: str
    text: str
    joint: str | None = None
    attempt: int = 1


@dataclass
class JointRange:
    """What the range step has seen of one joint, in ticks."""

    joint: str
    servo_id: int
    min_tick: int
    max_tick: int
    present: int
    ticks_per_deg: float
    positions: int                   # ticks per turn of the model
    seam_crossed: bool = False       # a jump of more than half a turn between two readings

    @property
    def span(self) -> int:
        return self.max_tick - self.min_tick

    @property
    def span_deg(self) -> float:
        return self.span / self.ticks_per_deg


@dataclass
class RangeSampler:
    """The running minimum, present and maximum tick of every joint."""

    joints: dict[int, JointRange] = field(default_factory=dict)
    samples: int = 0

    @classmethod
    def start(cls, template: Calibration, reading: Mapping[int, int]) -> "RangeSampler":
        sampler = cls()
        for joint in template.joints:
            tick = int(reading[joint.servo_id])
            sampler.joints[joint.servo_id] = JointRange(
                joint=joint.joint, servo_id=joint.servo_id, min_tick=tick, max_tick=tick,
                present=tick, ticks_per_deg=joint.ticks_per_deg, positions=joint.spec.positions)
        sampler.samples = 1
        return sampler

    def add(self, reading: Mapping[int, int]) -> None:
        for servo_id, entry in self.joints.items():
            tick = int(reading[servo_id])
            if abs(tick - entry.present) > entry.positions // 2:
                entry.seam_crossed = True
            entry.present = tick
            entry.min_tick = min(entry.min_tick, tick)
            entry.max_tick = max(entry.max_tick, tick)
        self.samples += 1


class WizardIO(Protocol):
    """How the wizard talks to a person (a terminal) or a test."""

    def say(self, text: str) -> None:
        """Information: what happens, what was measured."""

    def wait_enter(self, step: Step) -> None:
        """Show the step and block until the person presses Enter."""

    def begin_range(self, step: Step) -> None:
        """Show the range step; sampling starts."""

    def range_done(self) -> bool:
        """Whether Enter was pressed (polled while sampling; must not block)."""

    def show_range(self, sampler: RangeSampler, elapsed_s: float) -> None:
        """The live table: each joint's minimum, present and maximum (must not block)."""

    def end_range(self, sampler: RangeSampler, elapsed_s: float) -> None:
        """Sampling is over: the final table."""


def _axis_words(axis) -> str:
    names = ("x", "y", "z")
    if sum(1 for a in axis if abs(a) > 1e-9) == 1:
        i = next(i for i, a in enumerate(axis) if abs(a) > 1e-9)
        return ("+" if axis[i] > 0 else "-") + names[i]
    return "[" + ", ".join(f"{a:g}" for a in axis) + "]"


class CalibrationWizard:
    """The steps of the module docstring for the arm of ``controller`` (a connected
    :class:`~servokin.controller.ArmController`)."""

    def __init__(self, controller, io: WizardIO, *, sample_hz: float = SAMPLE_HZ,
                 direction_tries: int = DIRECTION_TRIES) -> None:
        self.controller = controller
        self.io = io
        self.template: Calibration = controller.calibration
        self.arm = controller.arm
        self.clock = controller.clock
        self.sleep = controller.sleep
        self.sample_hz = float(sample_hz)
        self.direction_tries = int(direction_tries)
        self.zero: dict[int, int] = {}
        self.ranges: RangeSampler | None = None
        self.directions: dict[str, int] = {}

    # -- the whole run -------------------------------------------------------------------------

    def run(self) -> Calibration:
        self.torque_off()
        self.zero_step()
        self.range_step()
        for joint in self.template.joints:
            self.direction_step(joint.joint)
        return self.result()

    def read(self) -> dict[int, int]:
        return dict(self.controller.present_ticks())

    # -- the steps -----------------------------------------------------------------------------

    def torque_off(self) -> None:
        self.controller.disable()
        self.io.say("Torque is OFF on every servo of the arm: support it, it can fall.")

    def zero_step(self) -> dict[int, int]:
        names = ", ".join(self.template.joint_names)
        self.io.wait_enter(Step("zero", "Move the arm to its zero pose (every joint at 0° of "
                                        f"the arm description: {names}) and press Enter."))
        self.zero = self.read()
        self.io.say("zero pose: " + ", ".join(
            f"{j.joint} at tick {self.zero[j.servo_id]}" for j in self.template.joints))
        return self.zero

    def range_step(self) -> RangeSampler:
        if not self.zero:
            raise RuntimeError("the zero step comes first")
        step = Step("range", "Move each joint slowly through its whole range, from one end "
                             "to the other, then press Enter.")
        sampler = RangeSampler.start(self.template, self.zero)
        period = 1.0 / self.sample_hz
        self.io.begin_range(step)
        t0 = self.clock()
        next_time = t0
        while True:
            done = self.io.range_done()
            sampler.add(self.read())
            self.io.show_range(sampler, self.clock() - t0)
            if done:
                break
            next_time += period
            pause = next_time - self.clock()
            if pause > 0:
                self.sleep(pause)
            else:
                next_time = self.clock()
        self.io.end_range(sampler, self.clock() - t0)
        self.ranges = sampler
        self._check_ranges(sampler)
        return sampler

    def _check_ranges(self, sampler: RangeSampler) -> None:
        problems = []
        for entry in sampler.joints.values():
            if entry.seam_crossed:
                problems.append(
                    f"joint {entry.joint} (servo {entry.servo_id}) crossed the servo's "
                    f"0/{entry.positions - 1} seam while sampling, so its range is not one "
                    "interval of ticks; turn the horn on the servo shaft so that the joint's "
                    "travel stays clear of the seam, then calibrate again")
            elif entry.span < MIN_RANGE_TICKS:
                problems.append(
                    f"joint {entry.joint} (servo {entry.servo_id}) moved only {entry.span} "
                    f"ticks ({entry.span_deg:.1f}°) during the range step; at least "
                    f"{MIN_RANGE_TICKS} ticks ({MIN_RANGE_TICKS / entry.ticks_per_deg:.1f}°) "
                    "are needed: move it from one end of its travel to the other while the "
                    "table is sampling")
        if problems:
            raise CalibrationRefused("range refused: " + "; ".join(problems)
                                     + ". Nothing was written.")

    def direction_step(self, joint_name: str) -> int:
        joint = self.template.joint(joint_name)
        ticks_needed = max(1, round(MIN_MOVE_DEG * joint.ticks_per_deg))
        for attempt in range(1, self.direction_tries + 1):
            before = self.read()
            self.io.wait_enter(Step("direction", self._direction_text(joint_name),
                                    joint=joint_name, attempt=attempt))
            after = self.read()
            moved = {j.joint: after[j.servo_id] - before[j.servo_id]
                     for j in self.template.joints}
            delta = moved[joint_name]
            if abs(delta) >= ticks_needed:
                direction = 1 if delta > 0 else -1
                self.directions[joint_name] = direction
                self.io.say(f"{joint_name}: ticks {'grew' if delta > 0 else 'shrank'} by "
                            f"{abs(delta)} when turned the positive way: direction "
                            f"{direction:+d}")
                return direction
            others = {n: d for n, d in moved.items() if n != joint_name and abs(d) >= ticks_needed}
            if others:
                which = max(others, key=lambda n: abs(others[n]))
                self.io.say(f"{joint_name} did not move ({delta:+d} ticks) but {which} did "
                            f"({others[which]:+d}): move {joint_name} only, please.")
            else:
                self.io.say(f"{joint_name} moved only {delta:+d} ticks; turn it at least "
                            f"{MIN_MOVE_DEG:g}° the positive way, then press Enter.")
        raise CalibrationRefused(
            f"direction of {joint_name} not measured: it did not move at least "
            f"{MIN_MOVE_DEG:g}° in {self.direction_tries} tries. Nothing was written.")

    def _direction_text(self, joint_name: str) -> str:
        index = self.arm.joint_names.index(joint_name)
        spec = self.arm.joints[index]
        zero = [0.0] * len(self.arm.joint_names)
        nudged = list(zero)
        nudged[index] = math.radians(10.0) if spec.revolute else 10.0
        a, b = self.arm.fk(zero).tip, self.arm.fk(nudged).tip
        shift = ", ".join(f"{v:+.2f}" for v in (b[i] - a[i] for i in range(3)))
        return (f"Turn {joint_name} the POSITIVE way (about its axis {_axis_words(spec.axis)} "
                f"by the right-hand rule: from the zero pose, +10° moves the hand by ({shift}) "
                f"{self.arm.units} in x, y, z) by at least {MIN_MOVE_DEG:g}°, then press Enter.")

    # -- the result ----------------------------------------------------------------------------

    def result(self) -> Calibration:
        """The measured calibration, bound to the arm; refuses inverted or too-small ranges."""
        if self.ranges is None or len(self.directions) != len(self.template.joints):
            raise RuntimeError("run the zero, range and direction steps first")
        joints = []
        for old in self.template.joints:
            entry = self.ranges.joints[old.servo_id]
            joint = measured_joint(old, zero_tick=self.zero[old.servo_id],
                                   direction=self.directions[old.joint],
                                   min_tick=entry.min_tick, max_tick=entry.max_tick,
                                   limits_deg=self.arm.limits_deg[
                                       self.arm.joint_names.index(old.joint)])
            joints.append(replace(joint, **self._frame_of(joint)))
        return Calibration(joints=tuple(joints), protocol=self.template.protocol,
                           baud=self.template.baud, arm=self.template.arm)

    def _frame_of(self, joint: JointCalibration) -> dict:
        """The settings the measured ticks stand on, as the servo holds them now, so that
        every connect can check them (another tool may re-zero the servo later): its
        Homing_Offset and, on DYNAMIXEL X, Drive_Mode's reverse bit."""
        bus, spec = self.controller.bus, joint.spec
        frame = {}
        if "Homing_Offset" in spec:
            frame["homing_offset"] = bus.read(joint.servo_id, "Homing_Offset")
        if "Drive_Mode" in spec and spec.family == "x":
            frame["drive_mode"] = bus.read(joint.servo_id, "Drive_Mode") & 0x01
        return frame


def measured_joint(template: JointCalibration, *, zero_tick: int, direction: int, min_tick: int,
                   max_tick: int, limits_deg: tuple[float, float]) -> JointCalibration:
    """One joint's calibration from its measurements, bound to its limits; raises
    :class:`CalibrationRefused` for an inverted or too small range, or one that does not
    overlap the joint's limits far enough to be used."""
    name = template.joint
    if min_tick > max_tick:
        raise CalibrationRefused(f"joint {name}: range {min_tick}..{max_tick} is inverted "
                                 "(minimum above maximum). Nothing was written.")
    if max_tick - min_tick < MIN_RANGE_TICKS:
        raise CalibrationRefused(
            f"joint {name}: range {min_tick}..{max_tick} spans only {max_tick - min_tick} "
            f"ticks; at least {MIN_RANGE_TICKS} are needed: move the joint through its whole "
            "range. Nothing was written.")
    try:
        joint = JointCalibration(joint=name, servo_id=template.servo_id, model=template.model,
                                 zero_tick=int(zero_tick), direction=int(direction),
                                 min_tick=int(min_tick), max_tick=int(max_tick),
                                 secondary=template.secondary)   # it follows, whatever the map
    except ValueError as error:
        raise CalibrationRefused(f"joint {name}: {error}. Nothing was written.") from None
    a, b = joint.ticks_to_angle(min_tick), joint.ticks_to_angle(max_tick)
    lo_meas, hi_meas = min(a, b), max(a, b)
    lo, hi = max(lo_meas, limits_deg[0]), min(hi_meas, limits_deg[1])
    usable_deg = hi - lo
    needed_deg = MIN_RANGE_TICKS / joint.ticks_per_deg
    if usable_deg < needed_deg:
        raise CalibrationRefused(
            f"joint {name}: the measured range is {lo_meas:.1f}..{hi_meas:.1f}° but the arm "
            f"allows {limits_deg[0]:g}..{limits_deg[1]:g}°, an overlap of "
            f"{max(usable_deg, 0.0):.1f}° (at least {needed_deg:.1f}° needed): the range looks "
            "inverted. Was the joint turned the positive way in the direction step, and was it "
            "at 0° in the zero step? Nothing was written.")
    return joint.with_limits(*limits_deg)
