"""What the jog does, without a terminal: the target, the solver, the step, and the moves.

:class:`JogSession` holds the state the screen shows and carries out each key's action. The
Textual app (:mod:`servokin.tui.jog`) only maps keys to these methods and draws
:meth:`JogSession.snapshot`; tests drive the same methods without it.

Solving happens here, in the caller's thread (one solve of the 3-DOF arm takes well under a
millisecond for CCD and at most a few tens for the Jacobian method with restarts); moving
happens in the :class:`~servokin.tui.mover.Mover` thread, so the UI never waits for servos.

The session turns torque on when it starts (at the present pose, so nothing jumps) and the
arm holds from then on. Which pose a solve starts from (the "current pose"): the pose this
session last commanded, while every servo holds; otherwise (nothing commanded yet, the last
move failed on a bus error, or a servo reports its torque off, e.g. after an overload, so the
arm may give way) the present pose read from the servos. Starting from the commanded pose makes ``e`` a true step of the method:
pressing it n times is n iterations from where the arm was sent, however far the servos have
got.

Directions (the thesis arm's frame: x to the arm's left, y up, z forward, the arm straight
forward along +z at rest): ↑/↓ = +y/−y, ←/→ = +x/−x (the arm's own left and right, as seen
by someone standing behind it), Page Up/Page Down ("next"/"previous") = +z/−z (forward, away
from the shoulder, and back). Another arm's frame is given with ``Axes.parse``
(``--axes UP,LEFT,FORWARD``, e.g. ``+z,+y,+x`` for the SO-100-like arm); by default the arm
file's own ``axes`` (:meth:`Axes.for_arm`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

from ..errors import UnreachableError, UsageError
from .mover import BusView, Mover

JOG_SOLVERS = ("ccd", "jacobian")   # the study's two methods, switched with `2`
SOLVER_WORDS = {"ccd": "CCD", "jacobian": "Jacobian"}
TURN_DEG = 15.0                      # one press of a/d (azimuth) or w/s (elevation)
ZOOM_FACTOR = 1.25                   # one press of z (in) or u (out)
DEFAULT_STEPS_PER_REACH = 30         # default step: about 1/30 of the arm's reach

_AXIS_NAMES = "xyz"


@dataclass(frozen=True)
class Axes:
    """Which base-frame axis (index 0..2, sign ±1) is up, left and forward for the user."""

    up: tuple[int, int] = (1, 1)
    left: tuple[int, int] = (0, 1)
    forward: tuple[int, int] = (2, 1)

    @classmethod
    def parse(cls, text: str) -> "Axes":
        """``"+y,+x,+z"`` (up, left, forward) -> Axes; a sign may be omitted (+)."""
        parts = [p.strip().lower() for p in str(text).split(",")]
        names = [part.lstrip("+-") for part in parts]
        picked: list[tuple[int, int]] = []
        if all(len(name) == 1 and name in _AXIS_NAMES for name in names):
            picked = [(_AXIS_NAMES.index(name), -1 if part.startswith("-") else 1)
                      for part, name in zip(parts, names)]
        if not picked or len(picked) != 3 or len({a for a, _ in picked}) != 3:
            raise UsageError(f"--axes: {text!r} is not three different axes for up, left and "
                             "forward", hint="for example +y,+x,+z (the thesis arm) or +z,+y,+x "
                                             "(the SO-100-like arm)")
        return cls(*picked)

    @classmethod
    def for_arm(cls, arm) -> "Axes":
        """The directions the arm file gives (its ``axes``), else the thesis arm's."""
        given = getattr(getattr(arm, "spec", None), "axes", None)
        return cls.parse(",".join(given)) if given else THESIS_AXES

    def __str__(self) -> str:
        return ",".join(("+" if s > 0 else "-") + _AXIS_NAMES[a]
                        for a, s in (self.up, self.left, self.forward))

    def unit(self, direction: str) -> tuple[float, float, float]:
        """The base-frame unit vector of a direction word."""
        try:
            name, flip = DIRECTIONS[direction]
        except KeyError:
            raise UsageError(f"unknown direction {direction!r}",
                             hint="one of " + ", ".join(DIRECTIONS)) from None
        axis, sign = getattr(self, name)
        x, y, z = (float(sign * flip) if k == axis else 0.0 for k in range(3))
        return x, y, z

    def coordinate(self, point: Sequence[float], name: str) -> float:
        """A point's coordinate along up, left or forward."""
        axis, sign = getattr(self, name)
        return sign * point[axis]


THESIS_AXES = Axes()
KEY_WORDS = {"up": "↑", "down": "↓", "left": "←", "right": "→", "forward": "Page Up",
             "back": "Page Down"}
DIRECTIONS = {"up": ("up", 1), "down": ("up", -1), "left": ("left", 1), "right": ("left", -1),
              "forward": ("forward", 1), "back": ("forward", -1)}


def step_ladder() -> list[float]:
    """Step sizes on a 1-2-5 ladder, from 1e-4 to 5e4 of the arm's units."""
    return [m * 10.0 ** e for e in range(-4, 5) for m in (1, 2, 5)]


def default_step(reach: float) -> float:
    """The ladder value nearest (in ratio) to reach / 30: 0.1 for the thesis arm."""
    wanted = max(reach, 1e-9) / DEFAULT_STEPS_PER_REACH
    return min(step_ladder(), key=lambda s: abs(math.log(s / wanted)))


@dataclass(frozen=True)
class SolveInfo:
    """The last solve, as the screen shows it."""

    kind: str                                  # "solve" (a target key) or "step" (`e`)
    solver: str
    target: tuple[float, float, float]
    reachable: bool
    converged: bool
    iterations: int
    error: float                               # solver's tip-to-target distance
    angles_deg: tuple[float, ...] | None       # the pose sent (None: nothing was sent)
    nearest: tuple[float, ...] | None = None   # when out of reach (x, y, z)
    message: str = ""
    seconds: float = 0.0


@dataclass(frozen=True)
class Snapshot:
    """Everything the screen draws, at one instant."""

    arm_name: str
    units: str
    joint_names: tuple[str, ...]
    ids: tuple[int, ...]
    target: tuple[float, float, float]
    tip: tuple[float, float, float]
    solver: str
    step: float
    track: bool
    show_fk: bool
    last: SolveInfo | None
    bus: BusView
    plot_open: bool
    message: str
    fk_joints: dict[str, tuple[float, float, float]]   # every joint's position (present pose)
    fk_tips: dict[str, tuple[float, float, float]]     # every end effector's

    @property
    def tip_error(self) -> float:
        return math.dist(self.tip, self.target)


class JogSession:
    """The jog's state and actions over a connected controller.

    ``plot`` is an object with ``turn(d_az_deg, d_el_deg)``, ``zoom(factor)``, ``observe`` and
    ``close()`` (:class:`servokin.plot.LivePlot`), or None. The session takes ownership of
    the controller and the plot: :meth:`close` stops the motion thread, closes the plot and
    closes the controller (holding, or torque off when the controller says so).
    """

    def __init__(self, controller, *, step: float | None = None, solver: str = "ccd",
                 axes: Axes | None = None, plot=None, track: bool = True,
                 mover: Mover | None = None, tip: str | None = None,
                 describe_error: Callable[[BaseException], str] = str) -> None:
        if solver not in JOG_SOLVERS:
            raise UsageError(f"the jog switches between {' and '.join(JOG_SOLVERS)}, not "
                             f"{solver!r}")
        self.controller = controller
        self.arm = controller.arm
        self.tip = self.arm.chain(tip).tip_name    # an unknown tip fails here, before the UI
        self.axes = axes if axes is not None else Axes.for_arm(self.arm)
        self.solver = solver
        reach = self.arm.workspace(self.tip).r_max
        self.step = default_step(reach) if step is None else _check_step(step)
        self.track = bool(track)
        self.show_fk = False
        self.plot = plot
        # how an error reads on the screen: the command line passes the text naming its
        # commands (servokin.cli.hints), which this layer does not import
        self.describe_error = describe_error
        self.mover = mover if mover is not None else Mover(controller,
                                                           describe_error=describe_error)
        if plot is not None:
            controller.observers.append(plot.observe)
        present = self.mover.view.present_deg
        x, y, z = controller.tip_at(present, self.tip)
        self.target: tuple[float, float, float] = (float(x), float(y), float(z))
        self.commanded_deg: tuple[float, ...] | None = None
        self.last: SolveInfo | None = None
        self.message = self._ready_message()
        self.left_state: str | None = None

    # -- life -------------------------------------------------------------------------------

    def start(self) -> "JogSession":
        """Turn torque on where the arm is (no jump) and start the motion thread.

        The jog holds the arm from the start: the target keys move from a pose that stays put
        between presses, and every way out (q, Esc, Ctrl-C, an error) finds the arm holding,
        or limp when the controller was asked for torque off on exit. A joint outside its
        calibrated range refuses torque (:class:`~servokin.errors.SafetyError`), and the jog
        does not start."""
        if not self.mover.started:
            if not self.controller.torque_on:
                self.controller.enable()
            # The servos stop by themselves if this process freezes or dies while jogging;
            # the motion thread's polls between moves keep it fed.
            self.controller.arm_watchdog()
            self.mover.resync()
        self.mover.start()
        return self

    def close(self) -> str:
        """Stop moving, close the plot, close the controller; returns the arm's state in
        words. Safe to call twice."""
        if self.left_state is not None:
            return self.left_state
        try:
            self.mover.stop()
        finally:
            try:
                if self.plot is not None:
                    try:
                        self.plot.close()
                    except Exception:  # a plot that died must not keep the arm from closing
                        pass
            finally:
                self.left_state = self.controller.close()
        return self.left_state

    def __enter__(self) -> "JogSession":
        try:
            return self.start()
        except BaseException:
            self.close()  # __exit__ does not run when __enter__ fails
            raise

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the keys ---------------------------------------------------------------------------

    def nudge(self, direction: str) -> None:
        """Move the target one step in a direction word (up, down, left, right, forward,
        back); with tracking on, solve for it and move there."""
        unit = self.axes.unit(direction)
        x, y, z = (t + self.step * u for t, u in zip(self.target, unit))
        self.target = (x, y, z)
        if self.track:
            self._solve(max_iter=None)
        else:
            self.message = f"target moved {direction}; press e to step the solver towards it"

    def single_step(self) -> None:
        """One iteration of the selected method from the current pose, and move there."""
        self._solve(max_iter=1)

    def toggle_solver(self) -> None:
        i = JOG_SOLVERS.index(self.solver)
        self.solver = JOG_SOLVERS[(i + 1) % len(JOG_SOLVERS)]
        self.message = f"solver: {SOLVER_WORDS[self.solver]}"

    def toggle_fk(self) -> None:
        self.show_fk = not self.show_fk
        self.message = ("forward-kinematics pose shown" if self.show_fk
                        else "forward-kinematics pose hidden")

    def toggle_track(self) -> None:
        self.track = not self.track
        self.message = ("tracking on: target keys solve and move" if self.track else
                        "tracking off: target keys only move the target; e steps towards it")

    def change_step(self, direction: int) -> None:
        """One rung up (direction > 0) or down the 1-2-5 ladder of step sizes."""
        ladder = step_ladder()
        if direction > 0:
            bigger = [s for s in ladder if s > self.step * (1 + 1e-9)]
            self.step = bigger[0] if bigger else self.step
        else:
            smaller = [s for s in ladder if s < self.step * (1 - 1e-9)]
            self.step = smaller[-1] if smaller else self.step
        self.message = f"step {self.step:g} {self.arm.units}"

    def turn_view(self, d_azimuth_deg: float, d_elevation_deg: float) -> None:
        if self._plot_call("turn", d_azimuth_deg, d_elevation_deg):
            self.message = (f"plot view turned {d_azimuth_deg:+g}° azimuth, "
                            f"{d_elevation_deg:+g}° elevation")

    def zoom_view(self, factor: float) -> None:
        if self._plot_call("zoom", factor):
            self.message = f"plot zoomed {'in' if factor > 1 else 'out'} (x{factor:g})"

    # -- showing ----------------------------------------------------------------------------

    def snapshot(self) -> Snapshot:
        view = self.mover.view
        q_rad = [math.radians(a) for a in view.present_deg]
        fk = self.arm.fk(q_rad)
        return Snapshot(
            arm_name=self.arm.name, units=self.arm.units,
            joint_names=tuple(self.controller.calibration.joint_names),
            ids=tuple(self.controller.calibration.ids), target=self.target,
            tip=tuple(fk.tips[self.tip]), solver=self.solver, step=self.step, track=self.track,
            show_fk=self.show_fk, last=self.last, bus=view, plot_open=self.plot is not None,
            message=self.message, fk_joints=dict(fk.joints), fk_tips=dict(fk.tips))

    # -- inside -----------------------------------------------------------------------------

    def _ready_message(self) -> str:
        """The first line of help; for a hand at the edge of its reach (the thesis arm at
        rest is stretched straight out) it names the key that makes room, since a step any
        other way would be out of reach at once."""
        ready = "ready: arrows, Page Up/Down move the target; q or Esc quits"
        space = self.arm.workspace()
        if math.dist(self.target, space.center) < space.r_max - self.step:
            return ready

        def inwards(direction):
            moved = [t + self.step * u for t, u in zip(self.target, self.axes.unit(direction))]
            return math.dist(moved, space.center)

        best = min(DIRECTIONS, key=inwards)
        return (f"ready: the arm is stretched out to its full reach; press {KEY_WORDS[best]} "
                f"({best}) first to give the other keys room. q or Esc quits")

    def current_pose_deg(self) -> tuple[float, ...]:
        """The pose a solve starts from (see the module docstring)."""
        view = self.mover.view
        # after a failed move the arm stopped short somewhere: start from where it is
        if self.commanded_deg is not None and view.holding and view.move != "failed":
            return self.commanded_deg
        return tuple(view.present_deg)

    def _solve(self, *, max_iter: int | None) -> None:
        kind = "step" if max_iter == 1 else "solve"
        start_deg = self.current_pose_deg()
        start_rad = [math.radians(a) for a in start_deg]
        t0 = time.perf_counter()
        try:
            # within the calibrated range: a pose the arm can take, or the nearest point
            result = self.controller.solve(self.target, tip=self.tip, solver=self.solver,
                                           start_rad=start_rad, max_iter=max_iter)
        except UnreachableError as error:
            seconds = time.perf_counter() - t0
            nearest = error.nearest
            self.last = SolveInfo(kind=kind, solver=self.solver, target=self.target,
                                  reachable=False, converged=False, iterations=0,
                                  error=float("nan") if error.distance is None
                                  else float(error.distance),
                                  angles_deg=None, nearest=nearest,
                                  message=self.describe_error(error),
                                  seconds=seconds)
            self.message = "target out of reach: the arm did not move"
            return
        seconds = time.perf_counter() - t0
        pose = self._full_pose(start_deg, result.joint_names, result.angles_deg)
        send = result.converged or kind == "step"
        self.last = SolveInfo(kind=kind, solver=result.solver, target=self.target,
                              reachable=True, converged=result.converged,
                              iterations=result.iterations, error=float(result.error),
                              angles_deg=pose if send else None, message=result.message,
                              seconds=seconds)
        if not send:
            self.message = (f"{SOLVER_WORDS[self.solver]} did not converge: the arm did not "
                            "move (press e to step on, or 2 to switch the solver)")
            return
        pose = self._clamp(pose)
        self.commanded_deg = pose
        # a step goes one iteration towards the target, not to it: its move has arrived
        # when the servos are at the step's pose (the tip's distance is shown on its own)
        self.mover.request(pose, None if kind == "step" else self.target)
        if kind == "step":
            self.message = (f"one {SOLVER_WORDS[self.solver]} step: error "
                            f"{result.error:.4g} {self.arm.units}")
            before = math.dist(self.controller.tip_at(start_deg, self.tip), self.target)
            if before <= self.arm.tolerance:
                self.message += " (already within tolerance)"
            elif result.error >= before * (1 - 1e-6):
                # the study's lesson: from a straight arm the Jacobian has no direction along it
                self.message += (" — no progress: a singular pose for the Jacobian method; "
                                 "2 switches to CCD" if self.solver == "jacobian"
                                 else " — no progress from this pose")
        else:
            self.message = f"moving to the target ({result.message})"

    def _full_pose(self, start_deg, joint_names, chain_deg) -> tuple[float, ...]:
        names = list(self.arm.joint_names)
        full = list(start_deg)
        for name, angle in zip(joint_names, chain_deg):
            full[names.index(name)] = float(angle)
        return tuple(full)

    def _clamp(self, pose_deg) -> tuple[float, ...]:
        """Into each joint's calibrated range, as the controller will: the pose recorded as
        commanded is then the one the servos are really sent to."""
        return self.controller.calibration.clamp_angles(pose_deg)[0]

    def _plot_call(self, name: str, *values) -> bool:
        if self.plot is None:
            self.message = "no plot open: start the jog with --plot to turn and zoom its view"
            return False
        try:
            getattr(self.plot, name)(*values)
        except Exception as error:  # the plot is a separate process; its failure is not ours
            self.message = f"the plot did not answer ({type(error).__name__}: {error})"
            return False
        return True


def _check_step(step) -> float:
    try:
        value = float(step)
    except (TypeError, ValueError):
        raise UsageError(f"--step must be a number, not {step!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"--step must be a positive number of the arm's units, not {step!r}")
    top = max(step_ladder())
    if value > top:
        # a step of 1e308 walked the target to inf, then NaN, in two key presses
        raise UsageError(f"--step must be at most {top:g} of the arm's units (the top of the "
                         f"+ key's ladder), not {step!r}")
    return value


__all__ = ["Axes", "DIRECTIONS", "JOG_SOLVERS", "JogSession", "Snapshot", "SolveInfo",
           "THESIS_AXES", "default_step", "step_ladder"]
