"""The rate of ``servokin mirror`` for six servos per arm on the simulated bus.

Two ``sim://`` buses (in-process, the unmodified vendor SDK on each) of six servos at 1 Mbps:
a leader (torque off) and a follower. Prints, per protocol (Feetech STS3215, Dynamixel
XL430-W250):

* the mirror loop run as fast as it goes (its own ceiling) and at the default 100 Hz: cycles
  per second and the lag (leader reading started -> follower goal written), median and 95th
  percentile;
* the same cycle (one sync read of six positions, one sync write of six goals) with the bare
  vendor SDK and nothing of servokin, as the peer: what servokin's calibration, safety checks
  and retry policy cost on top;
* the wire's own ceiling: the bytes of one cycle at the baud rate (10 bits per byte) plus the
  servos' return delays (their factory Return_Delay_Time, and 0 as LeRobot sets it), i.e.
  what a real bus allows.

The simulator answers at once (no wire timing on sim:// here), so the measured rates are
the software's; the wire ceiling says what a real bus would add. Target: >= 100 Hz.

    .venv/bin/python tools/bench_mirror.py [--seconds S]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from servokin import servos as tables  # noqa: E402
from servokin.calibration import Calibration, JointCalibration  # noqa: E402
from servokin.controller import ArmController  # noqa: E402
from servokin.buses.factory import open_bus  # noqa: E402
from servokin.kinematics import load_arm  # noqa: E402
from servokin.workflows.mirror import Mirror  # noqa: E402

IDS = (1, 2, 3, 4, 5, 6)
BAUD = 1_000_000
TARGET_HZ = 100.0
MODELS = {"feetech": tables.STS3215, "dxl2": tables.XL430_W250}

ARM = """name = "bench-six"
description = "six revolute joints in a row (only the joint count matters here)"
units = "mm"
tolerance = 0.5
"""


def six_arm(folder: Path):
    text = ARM
    parent = "base"
    for i in IDS:
        text += (f'\n[[joints]]\nname = "j{i}"\nparent = "{parent}"\naxis = [0, 1, 0]\n'
                 f"origin = [0, 0, 50]\nlimits_deg = [-90, 90]\nrest_deg = 0\n")
        parent = f"j{i}"
    text += '\n[[tips]]\nname = "tip"\nparent = "j6"\norigin = [0, 0, 30]\n'
    path = folder / "bench-six.toml"
    path.write_text(text)
    return load_arm(path)


def calibration(protocol: str) -> Calibration:
    spec = MODELS[protocol]
    joints = tuple(JointCalibration(joint=f"j{i}", servo_id=i, model=spec.name, zero_tick=2048,
                                    direction=1, min_tick=1000, max_tick=3100) for i in IDS)
    return Calibration(joints=joints, protocol=protocol, baud=BAUD)


def url(protocol: str) -> str:
    return (f"sim://?protocol={protocol}&ids={','.join(map(str, IDS))}"
            f"&model={MODELS[protocol].name}&baud={BAUD}")


def mirror_run(arm, protocol: str, rate_hz: float, seconds: float) -> dict:
    cal = calibration(protocol)
    follower = ArmController.open(url(protocol), arm, cal, speed_deg_s=180)
    leader = open_bus(url(protocol), protocol, baud=BAUD,
                      models={i: MODELS[protocol].name for i in IDS})
    mirror = Mirror(follower, leader, cal.bind(arm), rate_hz=rate_hz)
    try:
        mirror.start()
        report = mirror.run(seconds)
    finally:
        mirror.close()
    lags = sorted(report.lags_ms)
    return {"rate": report.rate_hz, "lag": statistics.median(lags),
            "p95": lags[int(0.95 * (len(lags) - 1))], "missed": report.missed}


def bare_sdk_run(protocol: str, seconds: float) -> float:
    """Cycles per second of a sync read of six positions + a sync write of six goals with
    the vendor SDK alone."""
    from servokin.buses import ports

    spec = MODELS[protocol]
    present = spec.register("Present_Position")
    goal = spec.register("Goal_Position")
    if protocol == "feetech":
        import scservo_sdk as sdk

        port = ports.feetech_port_handler(url(protocol))
        packet = sdk.PacketHandler(0)
    else:
        import dynamixel_sdk as sdk

        port = ports.dynamixel_port_handler(url(protocol))
        packet = sdk.PacketHandler(2.0)
    port.setBaudRate(BAUD)
    reader = sdk.GroupSyncRead(port, packet, present.address, present.size)
    for i in IDS:
        reader.addParam(i)
    cycles = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        reader.txRxPacket()
        positions = {i: reader.getData(i, present.address, present.size) for i in IDS}
        writer = sdk.GroupSyncWrite(port, packet, goal.address, goal.size)
        for i in IDS:
            writer.addParam(i, list(int(positions[i]).to_bytes(goal.size, "little")))
        writer.txPacket()
        cycles += 1
    elapsed = time.perf_counter() - t0
    port.closePort()
    return cycles / elapsed


def wire_ceiling_hz(protocol: str, return_delay_units: int | None = None) -> tuple[float, int]:
    """(cycles per second the wire allows, bytes per cycle) for a sync read of six
    positions and a sync write of six goals, with the servos' Return_Delay_Time (default:
    the model's factory value; 2 us per unit)."""
    spec = MODELS[protocol]
    size = spec.register("Present_Position").size
    n = len(IDS)
    if protocol == "feetech":
        request = 8 + n                    # FF FF FE len 82 addr size ids... checksum
        replies = n * (6 + size)           # FF FF id len err data checksum
        write = 8 + n * (1 + size)         # FF FF FE len 83 addr size (id data)... checksum
    else:
        request = 14 + n                   # header(4) id len(2) 82 addr(2) size(2) ids crc(2)
        replies = n * (11 + size)          # header(4) id len(2) 55 err data crc(2)
        write = 14 + n * (1 + size)
    total = request + replies + write
    units = spec.register("Return_Delay_Time").default if return_delay_units is None \
        else return_delay_units
    delay_s = n * units * 2e-6
    return 1.0 / (total * 10 / BAUD + delay_s), total


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs per line; the run with the median rate is shown")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        arm = six_arm(Path(folder))
        print(f"mirror, {len(IDS)} servos per arm, sim:// at {BAUD} bps without wire "
              f"timing, {args.seconds:g} s per run, median of {max(1, args.repeat)} runs")
        print(f"{'protocol':9} {'run':22} {'rate Hz':>9} {'lag ms':>8} {'p95 ms':>8}")
        ok = True
        for protocol in ("feetech", "dxl2"):
            for label, rate in (("as fast as it goes", 100000.0), ("asked 100 Hz", TARGET_HZ)):
                runs = sorted((mirror_run(arm, protocol, rate, args.seconds)
                               for _ in range(max(1, args.repeat))), key=lambda r: r["rate"])
                r = runs[len(runs) // 2]
                print(f"{protocol:9} {'mirror, ' + label:22} {r['rate']:9.1f} {r['lag']:8.3f} "
                      f"{r['p95']:8.3f}" + (f"  ({r['missed']} missed)" if r["missed"] else ""))
                if rate == TARGET_HZ:
                    ok = ok and r["rate"] >= 0.99 * TARGET_HZ
            peer = statistics.median(bare_sdk_run(protocol, args.seconds)
                                     for _ in range(max(1, args.repeat)))
            print(f"{protocol:9} {'bare SDK, same cycle':22} {peer:9.1f}")
            default_delay = MODELS[protocol].register("Return_Delay_Time").default
            for units in sorted({default_delay, 0}, reverse=True):
                ceiling, total = wire_ceiling_hz(protocol, units)
                print(f"{protocol:9} {'wire ceiling':22} {ceiling:9.1f}   ({total} bytes per "
                      f"cycle, return delay {units * 2} us per servo)")
        print(f"target >= {TARGET_HZ:g} Hz at 100 Hz asked: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
