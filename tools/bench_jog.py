"""How long a key press of ``servokin jog`` keeps the UI, while the arm moves.

Drives the real jog screen (Textual's headless pilot) over ``sim://`` with an adapter latency
(``latency-ms``, 16 ms = an FTDI adapter's default latency timer), pressing target keys faster
than the arm can follow. Prints, per solver:

* key action: the time the app spends in one target key's action (solve + hand the pose to
  the motion thread), median / 95th percentile / max;
* UI loop lag: how late a 5 ms timer on the UI's event loop fires meanwhile (the longest
  the screen could not have taken a key: the solve, redraws, and the motion thread's share of
  the interpreter while it talks to the bus);
* key to first goal, arm at rest: from a key pressed while no move runs until the motion
  thread writes the move's first goal (it may be in the middle of a between-moves poll);
* a bus read: one ``present_ticks`` of the three servos through the same SDK and latency;
* the moves: how many the motion thread finished or cut short, and the bus errors;
* request to first goal with the motion thread alone, reading the servos' health at every
  poll (the worst case for a key: the round is two reads per servo).

The claim checked: key handling never waits for the servos, so a key costs about the solve,
not a bus transaction (which costs at least the latency) nor a move (hundreds of ms).

    .venv/bin/python tools/bench_jog.py [--presses N] [--latency-ms L] [--protocol P] [--speed DEG_S]
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import time
import uuid
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from servokin.controller import ArmController  # noqa: E402
from servokin.cli.session import load_arm_and_calibration  # noqa: E402
from servokin.sim import BUSES  # noqa: E402
from servokin.tui.jog import JogApp  # noqa: E402
from servokin.tui.session import JogSession  # noqa: E402

CALIBRATION = {"dxl2": "calibration/thesis-arm-xl430.toml", "dxl1": None,
               "feetech": "calibration/thesis-arm-sts3215.toml"}
PROBE_S = 0.005
KEYS = ("up", "left", "down", "right", "pagedown", "pageup")


def _ms(values) -> str:
    values = sorted(values)
    p95 = values[min(len(values) - 1, int(0.95 * len(values)))]
    return (f"median {statistics.median(values) * 1e3:7.3f} ms   p95 {p95 * 1e3:7.3f} ms   "
            f"max {values[-1] * 1e3:7.3f} ms")


def run(protocol: str, solver: str, presses: int, latency_ms: float,
        speed_deg_s: float) -> None:
    name = f"bench{uuid.uuid4().hex[:6]}"
    args = argparse.Namespace(port=f"sim://{name}?protocol={protocol}&latency-ms={latency_ms:g}",
                              arm="calibration/thesis-arm.toml",
                              calibration=CALIBRATION[protocol])
    arm, calibration = load_arm_and_calibration(args)
    # the driver is told the adapter's latency, as the kernel's latency timer tells it on a
    # real USB adapter (it sizes the reply timeout from it)
    bus_options = {"latency_ms": latency_ms}
    controller = ArmController.open(args.port, arm, calibration, bus_options=bus_options,
                                    speed_deg_s=speed_deg_s)
    session = JogSession(controller, solver=solver)
    actions: list[float] = []
    loop_lag: list[float] = []
    waiting: list[float] = []
    to_first_goal: list[float] = []
    busy: list[int] = []
    real_nudge = session.nudge

    def timed_nudge(direction):
        at_rest = session.mover.idle
        t0 = time.perf_counter()
        if at_rest:
            waiting[:] = [t0]          # time the move's first goal from here
        real_nudge(direction)
        actions.append(time.perf_counter() - t0)

    def first_goal(sample):
        if waiting and sample.present_deg is None:   # a goal written (not a settle read)
            to_first_goal.append(time.perf_counter() - waiting.pop())
            waiting.clear()

    controller.observers.append(first_goal)

    session.nudge = timed_nudge

    async def probe(stop: asyncio.Event):
        # how late a 5 ms timer of the UI's event loop fires while keys and moves go on:
        # the longest the UI could not have answered a key
        while not stop.is_set():
            t0 = time.perf_counter()
            await asyncio.sleep(PROBE_S)
            loop_lag.append(time.perf_counter() - t0 - PROBE_S)

    async def main():
        app = JogApp(session)
        async with app.run_test(size=(130, 45)) as pilot:
            await pilot.pause()
            stop = asyncio.Event()
            task = asyncio.create_task(probe(stop))
            for i in range(presses):
                await pilot.press(KEYS[i % len(KEYS)])
                if not session.mover.idle:
                    busy.append(i)
            stop.set()
            await task
            session.mover.wait_idle(30.0)

    try:
        with session:
            asyncio.run(main())
        view = session.mover.view
        reads = []
        controller2 = ArmController.open(f"sim://{name}", arm, calibration,
                                         bus_options=bus_options)
        try:
            for _ in range(20):
                t0 = time.perf_counter()
                controller2.present_ticks()
                reads.append(time.perf_counter() - t0)
        finally:
            controller2.close()
    finally:
        BUSES.remove(name)
    print(f"{protocol:8s} {solver:8s} latency {latency_ms:g} ms, {speed_deg_s:g} deg/s, "
          f"{presses} presses")
    print(f"  key action     {_ms(actions)}")
    print(f"  UI loop lag    {_ms(loop_lag)}   ({len(loop_lag)} probes)")
    print(f"  presses handled while a move was running: {len(busy)} of {presses}")
    if to_first_goal:
        print(f"  key to first goal, arm at rest  {_ms(to_first_goal)}   "
              f"({len(to_first_goal)} presses)")
    print(f"  one bus read   {_ms(reads)}")
    print(f"  moves finished {view.moves}, bus errors {view.errors}, last move: {view.move}")


def first_goal_during_polls(protocol: str, latency_ms: float, requests: int = 25) -> None:
    """The motion thread alone, its health round due at every poll (the worst case): requests
    at random moments, timed until the first goal is written."""
    import random

    from servokin.tui.mover import Mover

    args = argparse.Namespace(port=f"sim://?protocol={protocol}&latency-ms={latency_ms:g}",
                              arm="calibration/thesis-arm.toml",
                              calibration=CALIBRATION[protocol])
    arm, calibration = load_arm_and_calibration(args)
    controller = ArmController.open(args.port, arm, calibration,
                                    bus_options={"latency_ms": latency_ms}, speed_deg_s=360.0)
    asked: list[float] = []
    delays: list[float] = []

    def first_goal(sample):
        if asked and sample.present_deg is None:
            delays.append(time.perf_counter() - asked.pop())

    controller.observers.append(first_goal)
    mover = Mover(controller, poll_s=0.01, health_s=0.0)
    rng = random.Random(1)
    try:
        pose = list(mover.view.present_deg)
        mover.start()
        for i in range(requests):
            time.sleep(rng.uniform(0.05, 0.2))
            pose[-1] += 2.0 if i % 2 else -2.0
            asked[:] = [time.perf_counter()]
            mover.request(tuple(pose))
            mover.wait_idle(10.0)
    finally:
        mover.stop()
        controller.close()
    print(f"{protocol:8s} motion thread polling health every 10 ms, latency {latency_ms:g} ms")
    print(f"  request to first goal  {_ms(delays)}   ({len(delays)} requests)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presses", type=int, default=60)
    parser.add_argument("--latency-ms", type=float, default=16.0)
    parser.add_argument("--protocol", choices=("dxl2", "feetech"), default="dxl2")
    parser.add_argument("--speed", type=float, default=10.0,
                        help="joint speed, deg/s (slow, so that keys come during moves)")
    options = parser.parse_args()
    for solver in ("ccd", "jacobian"):
        run(options.protocol, solver, options.presses, options.latency_ms, options.speed)
    first_goal_during_polls(options.protocol, options.latency_ms)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
