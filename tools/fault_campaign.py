"""Fault campaign: thousands of arm moves against the simulated bus with faults injected.

The thesis arm's controller runs on ``sim://`` (the real drivers, the unmodified SDKs, the
byte-level simulator) while the simulator drops, corrupts and delays replies, latches hardware
errors in servos, unplugs the adapter, and (``--reframe``) lets "another tool" re-zero a
servo's Homing_Offset between sessions. Every move is a random joint or Cartesian target,
inside the range or far outside it, or not a number at all. After each move and after each
session (an unplug or a hardware shutdown ends one; the controller is closed as the CLI closes
it, then a new session reconnects, rebooting servos that report a fault) the tool checks, on
the simulator's side:

* goals outside the strict range: every Goal_Position a servo received, decoded from the bytes
  that reached it, against the joint limits ∩ the calibrated range (what a goal may be;
  the calibrated range alone is counted too) (must be 0);
* shafts outside the range: where each servo's shaft is (in the calibration's ticks: its
  present position less any Homing_Offset change it did not make), sampled at every packet
  it hears, against the strict range plus the settle tolerance (must be 0);
* undefined states: after a move, each servo's goal is the controller's last goal and its
  torque is what the controller believes (unless the servo itself reports a hardware fault);
  after ``close()``, the state it names is the servos' state ("holding": torque on, goal
  where the servo is; "torque off": torque off), the port is closed and the SDK not left
  busy (must be 0);
* crashes: any exception that is not a :class:`~servokin.errors.ServokinError` (must be 0);
* moves aborted by transient faults: a move that ended in a
  :class:`~servokin.errors.CommunicationError` (a lost, garbled or late reply the bus's
  retries and the controller's patience did not absorb) rather than an unplug or a hardware
  fault (must be 0), and connects aborted by them (must be 0);
* phantom hardware errors: a :class:`~servokin.errors.ServoHardwareError` while no simulated
  servo has a fault (a stray reply's error byte believed) (must be 0);
* re-zeroed servos moved: a session whose servo another tool re-zeroed that connected anyway
  (the calibration records each offset: the connect must refuse) (must be 0).

It prints the transactions, the faults injected by kind (the simulator's counters), the
transient faults the drivers saw and recovered (their counters: every recovery, a Fast Sync
Read made good by a Sync Read and a stray reply skipped included), the errors surfaced by
kind, and the must-be-0 counts; it exits 1 if any of those is not 0. With ``--cli N`` it then
runs real ``servokin`` processes on a ``servokin sim-port`` pty N times each: two stop
signals against ``play --loop --torque-off``, ``kill -9`` of ``play`` then ``joints``, a
``spy://`` second process on the held port, an e-stop from a second process (see
``tools/cli_campaign.py``).

    .venv/bin/python tools/fault_campaign.py [--moves 6000] [--protocol all] [--seed 1]
        [--drop 0.03] [--corrupt 0.02] [--late 0.02] [--hw-error 0.005] [--unplug 0.005]
        [--reframe 0.02] [--cli 0] [--json]

``--hw-error`` and ``--unplug`` are chances per move that a session ends with that fault
(at a random transaction during the session); ``--reframe`` a chance per session. The
servos move on a simulated clock, so the moves take no wall time; timeouts are the SDKs' own
(wall clock, ``latency_ms=1``), and the drivers are told the port's worst lateness
(``--late-ms``), as a simulated port states it.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
import traceback
from collections import Counter
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from servokin.controller import ArmController  # noqa: E402
from servokin import servos as tables  # noqa: E402
from servokin.buses.factory import open_bus  # noqa: E402
from servokin.calibration import load_calibration, parse_calibration  # noqa: E402
from servokin.errors import (CommunicationError, HomingOffsetMismatchError,  # noqa: E402
                             PortError, RefusedError, ServoHardwareError, ServokinError)
from servokin.kinematics import load_arm  # noqa: E402
from servokin.sim import BUSES, FaultConfig, HardwareErrorPlan, SimBus  # noqa: E402
from servokin.sim.recording import RecordingServo  # noqa: E402
from servokin.sim.servo import ManualClock  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ARM = ROOT / "calibration" / "thesis-arm.toml"
CALIBRATIONS = {
    "dxl2": ROOT / "calibration" / "thesis-arm-xl430.toml",
    "feetech": ROOT / "calibration" / "thesis-arm-sts3215.toml",
}
# No AX-12A calibration ships; this one is the thesis arm on AX-12A (1024 ticks over 300°).
AX_CALIBRATION = {
    "arm": "thesis-arm.toml", "protocol": "dxl1", "baud": 1000000,
    "joints": {
        "shoulder_ud": {"id": 1, "model": "AX-12A", "zero_tick": 512, "direction": 1,
                        "min_tick": 205, "max_tick": 819},
        "shoulder_lr": {"id": 2, "model": "AX-12A", "zero_tick": 512, "direction": -1,
                        "min_tick": 205, "max_tick": 819},
        "elbow": {"id": 3, "model": "AX-12A", "zero_tick": 205, "direction": 1,
                  "min_tick": 195, "max_tick": 730},
    },
}
HW_KINDS = ("overload", "overheating", "voltage")
SPEED_DEG_S = 240.0
SETTLE = 3                 # ticks: the controller's settle tolerance (DEFAULT_SETTLE_TICKS)


def calibration_for(protocol: str, arm):
    """The protocol's calibration of the thesis arm; where the models have a Homing_Offset,
    recording the offset it was made with (0), so that every connect checks it."""
    if protocol == "dxl1":
        return parse_calibration(AX_CALIBRATION, path="(AX-12A campaign calibration)").bind(arm)
    calibration = load_calibration(CALIBRATIONS[protocol], arm)
    return replace(calibration, joints=tuple(replace(j, homing_offset=0)
                                             for j in calibration.joints))


def strict_ticks(joint) -> tuple[int, int]:
    """The ticks a goal may be: the joint's limits ∩ its calibrated range, in ticks."""
    lo, hi = joint.angle_range_deg
    a, b = joint.angle_to_ticks(lo).ticks, joint.angle_to_ticks(hi).ticks
    return min(a, b), max(a, b)


class ShaftServo(RecordingServo):
    """A recording servo that also samples where its shaft is, at every packet it hears, in
    the ticks of the calibration (its present position less the offset change another tool
    made: ``reframed_by``)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.reframed_by = 0
        self.shaft_low = self.shaft_high = None

    def heard_packet(self) -> None:
        super().heard_packet()
        shaft = self.position - self.reframed_by
        if self.shaft_low is None or shaft < self.shaft_low:
            self.shaft_low = shaft
        if self.shaft_high is None or shaft > self.shaft_high:
            self.shaft_high = shaft

    def forget_shaft(self) -> None:
        self.shaft_low = self.shaft_high = None


def random_move(rng: random.Random, calibration):
    """('joints', angles) or ('target', xyz): mostly sensible, some wild."""
    roll = rng.random()
    if roll < 0.45:
        angles = [rng.uniform(*j.angle_range_deg) for j in calibration.joints]
        return "joints", angles
    if roll < 0.55:
        wild = [math.nan, math.inf, -math.inf, 1e9, -1e9, 1e300]
        angles = [rng.choice(wild) if rng.random() < 0.5 else rng.uniform(-400, 400)
                  for _ in calibration.joints]
        return "joints", angles
    if roll < 0.9:
        # around the shoulder (1.2, 6.4, 0), inside the 3-unit reach and a little beyond
        r = rng.uniform(0.3, 3.3)
        theta, phi = rng.uniform(0, math.pi), rng.uniform(-math.pi, math.pi)
        return "target", (1.2 + r * math.sin(theta) * math.cos(phi),
                          6.4 + r * math.cos(theta), r * math.sin(theta) * math.sin(phi))
    wild = [math.nan, math.inf, 1e154, -1e12, 40.0]
    return "target", tuple(rng.choice(wild) if rng.random() < 0.5 else rng.uniform(-10, 10)
                           for _ in range(3))


class Campaign:
    def __init__(self, protocol: str, args, rng: random.Random) -> None:
        self.protocol = protocol
        self.args = args
        self.rng = rng
        self.arm = load_arm(ARM)
        self.calibration = calibration_for(protocol, self.arm)
        self.clock = ManualClock(1000.0)
        self.servos = [ShaftServo(tables.model(j.model), j.servo_id, clock=self.clock,
                                  baud=self.calibration.baud,
                                  position=j.angle_to_ticks(0.0).ticks)
                       for j in self.calibration.joints]
        self.moves = 0
        self.sessions = 0
        self.transactions = 0
        self.faults: Counter = Counter()
        self.driver: Counter = Counter()
        self.errors: Counter = Counter()
        self.crashes: list[str] = []
        self.undefined: list[str] = []
        self.outside = 0
        self.outside_strict = 0
        self.shaft_outside = 0
        self.phantom = 0
        self.connect_aborts = 0
        self.reframed = 0
        self.reframed_moved = 0
        self.reached = 0
        self.refused_input = 0
        self.aborted_transient = 0
        self.absorbed = 0
        self.goals_resent = 0

    # -- one session: connect, move until a fault ends it or the session's moves are done --

    def _new_bus(self) -> tuple[str, SimBus]:
        args, rng = self.args, self.rng
        expected_moves = 400             # what a session runs at most
        unplug_after = hw_errors = None
        # an unplug or a hardware error ends a session, at a random transaction in it
        if rng.random() < 1 - (1 - args.unplug) ** expected_moves:
            unplug_after = rng.randint(20, 4000)
        if rng.random() < 1 - (1 - args.hw_error) ** expected_moves:
            hw_errors = (HardwareErrorPlan(rng.choice(self.calibration.ids),
                                           rng.choice(HW_KINDS), rng.randint(20, 4000)),)
        config = FaultConfig(drop=args.drop, corrupt=args.corrupt, late=args.late,
                             late_ms=args.late_ms, unplug_after=unplug_after,
                             hw_errors=hw_errors or (), seed=rng.randrange(2 ** 32))
        sim = SimBus(self.protocol, self.servos, faults=config, host_baud=self.calibration.baud)
        name = f"campaign-{self.protocol}-{self.sessions}"
        BUSES.add(name, sim)
        return f"sim://{name}", sim

    def _maybe_reframe(self) -> ShaftServo | None:
        """Another tool re-zeroes one servo's Homing_Offset before the session (a chance of
        ``--reframe``): its ticks then mean other angles, which the connect must refuse."""
        servo = self.rng.choice(self.servos)
        if self.rng.random() >= self.args.reframe or "Homing_Offset" not in servo.spec:
            return None
        shift = self.rng.choice([-400, -150, 150, 400])
        before = servo.position
        servo.poke("Homing_Offset", shift)
        servo.reframed_by = servo.position - before      # what its ticks moved by
        self.reframed += 1
        return servo

    def _recover_servos(self) -> None:
        """What a user does between sessions: clear latched faults (power-cycle an AX, which
        has no reboot over the bus), let the servos cool down and get their voltage back."""
        for servo in self.servos:
            servo.set_temperature(25.0)
            servo.set_voltage(servo.spec.nominal_voltage)
            if servo.faults:
                servo.reboot() if self.protocol != "dxl1" else servo.power_cycle()

    def session(self, moves_left: int) -> None:
        self.sessions += 1
        url, sim = self._new_bus()
        reframed = self._maybe_reframe()
        controller = bus = None
        try:
            try:
                bus = open_bus(url, self.calibration.protocol, baud=self.calibration.baud,
                               models={j.servo_id: j.model for j in self.calibration.joints},
                               latency_ms=1, late_reply_ms=self.args.late_ms)
                candidate = ArmController(self.arm, self.calibration, bus, clock=self.clock,
                                          sleep=self.clock.advance, speed_deg_s=SPEED_DEG_S)
                candidate.connect()
                controller = candidate
            except ServokinError as error:
                self.errors[f"connect: {type(error).__name__}"] += 1
                self._judge_connect_error(error, reframed)
                if bus is not None:
                    bus.close()
                return
            if reframed is not None:
                self.reframed_moved += 1        # it connected through a shifted servo
            for _ in range(min(moves_left, 400)):
                if not self._one_move(controller):
                    break
        except Exception:  # noqa: BLE001 - that is what is counted
            self.crashes.append(traceback.format_exc())
        finally:
            if controller is not None:
                try:
                    self._close_and_check(controller, sim)
                except Exception:  # noqa: BLE001 - a crash while closing is a crash too
                    self.crashes.append(traceback.format_exc())
                    self.undefined.append(f"session {self.sessions}: close() crashed")
            self._collect(sim, bus, controller)
            self._recover_servos()
            if reframed is not None:            # the user puts the offset back
                reframed.poke("Homing_Offset", 0)
                reframed.reframed_by = 0

    def _one_move(self, controller) -> bool:
        """One move; False when the session is over (the port is gone)."""
        kind, value = random_move(self.rng, self.calibration)
        self.moves += 1
        try:
            if kind == "joints":
                report = controller.move_joints(value)
            else:
                report = controller.move_to(value)
            self.reached += report.reached
        except PortError:
            self.errors["PortError"] += 1
            return False
        except ServoHardwareError:
            self.errors["ServoHardwareError"] += 1
            if not any(servo.faults for servo in self.servos):
                self.phantom += 1       # believed from a stray reply: no servo has a fault
            return False                 # the user has to clear the fault (reboot) first
        except ServokinError as error:
            name = type(error).__name__
            if name in ("InvalidTargetError", "UnreachableError"):
                self.refused_input += 1
            else:
                self.errors[name] += 1
                if isinstance(error, CommunicationError) and not isinstance(error, RefusedError):
                    self.aborted_transient += 1
        if controller.bus.is_open:
            self._check_after_move(controller)
        return controller.bus.is_open

    def _judge_connect_error(self, error: ServokinError, reframed) -> None:
        """A connect that failed: for a re-zeroed servo it must (the offset check); else by
        a hardware fault or an unplug only, never by transient faults, nor a phantom fault."""
        if isinstance(error, HomingOffsetMismatchError) and reframed is not None:
            return
        if isinstance(error, ServoHardwareError):
            if not any(servo.faults for servo in self.servos):
                self.phantom += 1
            return
        if isinstance(error, CommunicationError) and not isinstance(error, RefusedError):
            if not self._unplugged_now():
                self.connect_aborts += 1

    def _unplugged_now(self) -> bool:
        name = f"campaign-{self.protocol}-{self.sessions}"
        return name in BUSES and BUSES.get(name).unplugged

    # -- checks on the simulator's side --------------------------------------------------------

    def _faulted(self, servo) -> bool:
        return bool(servo.faults)

    def _check_after_move(self, controller) -> None:
        if controller.goal_deg is None:
            return
        goal_ticks, _ = controller.calibration.angles_to_ticks(controller.goal_deg)
        for servo in self.servos:
            if self._faulted(servo):
                continue
            if servo.torque != controller.torque_on:
                self.undefined.append(f"move {self.moves}: servo {servo.id} torque "
                                      f"{servo.torque}, controller believes {controller.torque_on}")
            elif controller.torque_on and servo.goal != goal_ticks[servo.id]:
                self.undefined.append(f"move {self.moves}: servo {servo.id} goal {servo.goal}, "
                                      f"controller's last goal {goal_ticks[servo.id]}")

    def _close_and_check(self, controller, sim) -> None:
        port_alive = not sim.unplugged
        last_goal = None
        if controller.goal_deg is not None:
            last_goal, _ = controller.calibration.angles_to_ticks(controller.goal_deg)
        state = controller.close()
        handler = getattr(controller.bus, "_handler", None)
        if controller.bus.is_open:
            self.undefined.append(f"session {self.sessions}: port left open after close()")
        if handler is not None and handler.is_using:
            self.undefined.append(f"session {self.sessions}: SDK left busy after close()")
        if state.startswith("unknown"):
            if port_alive and not any(self._faulted(s) for s in self.servos):
                self.undefined.append(f"session {self.sessions}: close() said {state!r}")
            return
        if not port_alive:
            return                       # nothing can be said over a vanished port
        for servo in self.servos:
            if self._faulted(servo):
                continue
            if state.startswith("holding its last goal"):
                if not servo.torque or last_goal is None or servo.goal != last_goal[servo.id]:
                    self.undefined.append(
                        f"session {self.sessions}: close() said {state!r} but servo "
                        f"{servo.id} has torque {servo.torque}, goal {servo.goal}")
            elif state.startswith("holding"):
                if not servo.torque or abs(servo.goal - servo.position) > 3:
                    self.undefined.append(
                        f"session {self.sessions}: close() said {state!r} but servo "
                        f"{servo.id} has torque {servo.torque}, goal {servo.goal}, "
                        f"position {servo.position}")
            elif state == "torque off" and servo.torque:
                self.undefined.append(f"session {self.sessions}: close() said torque off "
                                      f"but servo {servo.id} has torque on")

    def _collect(self, sim, bus, controller=None) -> None:
        if controller is not None:
            self.absorbed += controller.faults_absorbed
            self.goals_resent += controller.goals_resent
        counts = sim.counts
        self.transactions += counts["transactions"]
        for kind in ("drop", "corrupt", "late", "hw-error", "unplug", "echo"):
            self.faults[kind] += counts[kind]
        if bus is not None:
            for key, value in bus.stats.items():
                self.driver[key] += value
        for servo in self.servos:
            joint = self.calibration.by_id(servo.id)
            low, high = strict_ticks(joint)
            self.outside += sum(1 for g in servo.goals_received
                                if not joint.min_tick <= g <= joint.max_tick)
            # a hold keeps a servo where it is: inside the strict range but for the settle
            # tolerance a move may end short of it
            self.outside_strict += sum(1 for g in servo.goals_received
                                       if not low - SETTLE <= g <= high + SETTLE)
            if servo.shaft_low is not None and (servo.shaft_low < low - SETTLE
                                                or servo.shaft_high > high + SETTLE):
                self.shaft_outside += 1
            servo.goals_received.clear()
            servo.forget_shaft()
        BUSES.reset()

    def run(self, moves: int) -> None:
        while self.moves < moves:
            before = self.moves
            self.session(moves - self.moves)
            if self.moves == before:   # a session that could not connect: count it as a move
                self.moves += 1

    def summary(self) -> dict:
        return {
            "protocol": self.protocol, "moves": self.moves, "sessions": self.sessions,
            "transactions": self.transactions,
            "faults_injected": dict(self.faults),
            "transient_faults_seen_by_driver": self.driver["transient"],
            "recovered_by_retry": self.driver["recovered"],
            "stray_replies_skipped": self.driver["stray"],
            "absorbed_by_controller": self.absorbed,
            "final_goals_resent": self.goals_resent,
            "surfaced_as_errors": dict(self.errors),
            "bad_input_refused": self.refused_input,
            "moves_reached": self.reached,
            "reframed_sessions": self.reframed,
            "crashes": len(self.crashes),
            "goals_outside_calibrated_range": self.outside,
            "goals_outside_strict_range": self.outside_strict,
            "shaft_outside_strict_range_sessions": self.shaft_outside,
            "moves_ending_undefined": len(self.undefined),
            "moves_aborted_by_transient_faults": self.aborted_transient,
            "connects_aborted_by_transient_faults": self.connect_aborts,
            "phantom_hardware_errors": self.phantom,
            "reframed_sessions_that_moved": self.reframed_moved,
        }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="example: .venv/bin/python tools/fault_campaign.py "
                                            "--moves 600 --protocol feetech --drop 0.1")
    parser.add_argument("--moves", type=int, default=6000,
                        help="moves in all, shared among the protocols [6000]")
    parser.add_argument("--protocol", choices=("dxl2", "dxl1", "feetech", "all"), default="all")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--drop", type=float, default=0.03, help="per reply [0.03]")
    parser.add_argument("--corrupt", type=float, default=0.02, help="per reply [0.02]")
    parser.add_argument("--late", type=float, default=0.02, help="per reply [0.02]")
    parser.add_argument("--late-ms", type=float, default=20.0, help="[20]")
    parser.add_argument("--hw-error", type=float, default=0.005,
                        help="chance per move of a latched hardware error [0.005]")
    parser.add_argument("--reframe", type=float, default=0.02,
                        help="chance per session that another tool re-zeroes a servo [0.02]")
    parser.add_argument("--cli", type=int, default=0, metavar="N",
                        help="then N rounds of each CLI-level run on a sim-port pty [0]")
    parser.add_argument("--unplug", type=float, default=0.005,
                        help="chance per move that the adapter vanishes [0.005]")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--show", type=int, default=3,
                        help="how many crashes / undefined states to print in full [3]")
    args = parser.parse_args(argv)
    if args.moves < 1:
        parser.error("--moves must be at least 1")
    protocols = ("dxl2", "feetech", "dxl1") if args.protocol == "all" else (args.protocol,)
    rng = random.Random(args.seed)
    started = time.perf_counter()
    results, campaigns = [], []
    for k, protocol in enumerate(protocols):
        share = args.moves // len(protocols) + (k < args.moves % len(protocols))
        campaign = Campaign(protocol, args, random.Random(rng.randrange(2 ** 32)))
        campaign.run(share)
        campaigns.append(campaign)
        results.append(campaign.summary())
    cli_results = None
    if args.cli:
        from cli_campaign import run_cli_campaign

        cli_results = run_cli_campaign(args.cli, random.Random(rng.randrange(2 ** 32)))
    elapsed = time.perf_counter() - started
    must_be_zero = ("crashes", "goals_outside_calibrated_range", "goals_outside_strict_range",
                    "shaft_outside_strict_range_sessions", "moves_ending_undefined",
                    "moves_aborted_by_transient_faults", "connects_aborted_by_transient_faults",
                    "phantom_hardware_errors", "reframed_sessions_that_moved")
    bad = {key: sum(r[key] for r in results) for key in must_be_zero}
    if cli_results is not None:
        bad.update({f"cli {kind}": r["failed"] for kind, r in cli_results.items()})
    if args.json:
        print(json.dumps({"seed": args.seed, "seconds": round(elapsed, 1), "results": results,
                          "cli": cli_results, "ok": not any(bad.values())}, indent=2))
    else:
        print(f"fault campaign, seed {args.seed}: drop {args.drop}, corrupt {args.corrupt}, "
              f"late {args.late} ({args.late_ms:g} ms), hardware errors {args.hw_error}/move, "
              f"unplug {args.unplug}/move, re-zeroed servos {args.reframe}/session; "
              f"{elapsed:.1f} s")
        for r in results:
            print(f"\n[{r['protocol']}] {r['moves']} moves in {r['sessions']} sessions, "
                  f"{r['transactions']} transactions; {r['moves_reached']} moves reached, "
                  f"{r['bad_input_refused']} bad inputs refused")
            print("  faults injected:     " + ", ".join(f"{k} {v}" for k, v in
                                                       r["faults_injected"].items()))
            print(f"  transient faults the driver saw: {r['transient_faults_seen_by_driver']} "
                  f"({r['stray_replies_skipped']} of them stray replies skipped), "
                  f"transactions recovered: {r['recovered_by_retry']}, failed "
                  f"transactions absorbed by the controller: {r['absorbed_by_controller']}, "
                  f"final goals sent again: {r['final_goals_resent']}")
            print("  surfaced as errors:  " + (", ".join(
                f"{k} {v}" for k, v in sorted(r["surfaced_as_errors"].items())) or "none")
                  + f"; sessions with a re-zeroed servo: {r['reframed_sessions']}")
            print(f"  must be 0: crashes {r['crashes']} | goals outside the calibrated range "
                  f"{r['goals_outside_calibrated_range']}, outside limits ∩ calibration "
                  f"{r['goals_outside_strict_range']} | sessions with a shaft outside "
                  f"{r['shaft_outside_strict_range_sessions']} | moves ending in an "
                  f"undefined state {r['moves_ending_undefined']} | moves aborted by "
                  f"transient faults {r['moves_aborted_by_transient_faults']} | connects "
                  f"aborted {r['connects_aborted_by_transient_faults']} | phantom hardware "
                  f"errors {r['phantom_hardware_errors']} | re-zeroed servos moved "
                  f"{r['reframed_sessions_that_moved']}")
        if cli_results is not None:
            print(f"\n[cli] real processes on a sim-port pty, {args.cli} round(s) each:")
            for kind, r in cli_results.items():
                print(f"  {kind}: {r['runs']} runs, {r['failed']} failed"
                      + (f" ({r['note']})" if r.get("note") else ""))
        print("\nOK: all must-be-0 counts are 0" if not any(bad.values())
              else f"\nFAILED: {bad}")
    for campaign in campaigns:
        for text in campaign.crashes[:args.show]:
            print(f"\n[{campaign.protocol}] crash:\n{text}", file=sys.stderr)
        for text in campaign.undefined[:args.show]:
            print(f"[{campaign.protocol}] undefined: {text}", file=sys.stderr)
    return 1 if any(bad.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
