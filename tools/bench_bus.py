"""Time per transaction of the unmodified SDKs through the simulated bus.

For each protocol and transaction, prints the median and 95th percentile wall time through
``sim://`` (in-process, synchronous) and through ``servokin sim-port`` (a pseudo-terminal
served by another process), beside the time the same bytes (request + replies) take on the
wire at 1 Mbps (10 bits per byte, no return delay). Target: a read through sim:// takes at
most 0.1 ms (median), so tests of whole control loops stay fast. (sim-port runs here with
``--wire-timing 0``, as sim:// does by default.)

Then wire timing: a 4-byte READ of one XL430 (14 bytes out, 15 back) at 57600 and 1 Mbps,
round trip through ``servokin sim-port`` (wire timing on, its default) and through
``sim://?wire-timing=1``, beside the computed wire time: the bytes at the baud rate plus the
servo's Return Delay Time (250 x 2 us). Target: never below the computed time (min >= wire),
and the median close above it.

    .venv/bin/python tools/bench_bus.py [--samples N] [--no-pty] [--only-wire]
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dynamixel_sdk as dsdk  # noqa: E402
import scservo_sdk as ssdk  # noqa: E402

from servokin.buses import ports  # noqa: E402
from servokin import servos as tables  # noqa: E402

IDS = (1, 2, 3)
WIRE_BPS = 1_000_000
READ_TARGET_MS = 0.1


def dxl2_transactions(port, packet):
    x = tables.XL430_W250.registers
    position, goal = x["Present_Position"].address, x["Goal_Position"].address
    sync = dsdk.GroupSyncRead(port, packet, position, 4)
    for i in IDS:
        sync.addParam(i)
    writer = dsdk.GroupSyncWrite(port, packet, goal, 4)
    for i in IDS:
        writer.addParam(i, list((2048).to_bytes(4, "little")))
    bulk = dsdk.GroupBulkRead(port, packet)
    for i in IDS:
        bulk.addParam(i, position, 4)
    return [
        ("ping", lambda: packet.ping(port, 1)[1]),
        ("read 4 bytes", lambda: packet.read4ByteTxRx(port, 1, position)[1]),
        ("write 4 bytes", lambda: packet.write4ByteTxRx(port, 1, goal, 2048)[0]),
        ("sync read 3x4", sync.txRxPacket),
        ("fast sync read 3x4", sync.fastSyncRead),
        ("bulk read 3x4", bulk.txRxPacket),
        ("sync write 3x4", writer.txPacket),
    ]


def dxl1_transactions(port, packet):
    ax = tables.AX_12A.registers
    position, goal = ax["Present_Position"].address, ax["Goal_Position"].address
    writer = dsdk.GroupSyncWrite(port, packet, goal, 2)
    for i in IDS:
        writer.addParam(i, [0x00, 0x02])
    return [
        ("ping (+ read model)", lambda: packet.ping(port, 1)[1]),
        ("read 2 bytes", lambda: packet.read2ByteTxRx(port, 1, position)[1]),
        ("write 2 bytes", lambda: packet.write2ByteTxRx(port, 1, goal, 512)[0]),
        ("sync write 3x2", writer.txPacket),
    ]


def feetech_transactions(port, packet):
    sts = tables.STS3215.registers
    position, goal = sts["Present_Position"].address, sts["Goal_Position"].address
    sync = ssdk.GroupSyncRead(port, packet, position, 2)
    for i in IDS:
        sync.addParam(i)
    writer = ssdk.GroupSyncWrite(port, packet, goal, 2)
    for i in IDS:
        writer.addParam(i, [0x00, 0x08])
    return [
        ("ping (+ read model)", lambda: packet.ping(port, 1)[1]),
        ("read 2 bytes", lambda: packet.read2ByteTxRx(port, 1, position)[1]),
        ("write 2 bytes", lambda: packet.write2ByteTxRx(port, 1, goal, 2048)[0]),
        ("sync read 3x2", sync.txRxPacket),
        ("sync write 3x2", writer.txPacket),
    ]


PROTOCOLS = {
    "dxl2": (lambda p: ports.dynamixel_port_handler(p), lambda: dsdk.PacketHandler(2.0),
             dsdk.PortHandler, dxl2_transactions),
    "dxl1": (lambda p: ports.dynamixel_port_handler(p), lambda: dsdk.PacketHandler(1.0),
             dsdk.PortHandler, dxl1_transactions),
    "feetech": (lambda p: ports.feetech_port_handler(p), lambda: ssdk.PacketHandler(0),
                ssdk.PortHandler, feetech_transactions),
}


def timings(call, samples: int) -> tuple[list[float], int]:
    """Wall times in ms, and how many transactions failed (counted, never hidden)."""
    for _ in range(20):
        call()
    out = []
    failed = 0
    for _ in range(samples):
        start = time.perf_counter()
        result = call()
        out.append((time.perf_counter() - start) * 1000.0)
        failed += result != 0
    return out, failed


def stats(measured: tuple[list[float], int]) -> tuple[float, float, int]:
    values, failed = measured
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))]
    return statistics.median(ordered), p95, failed


def start_sim_port(protocol: str, *extra: str):
    proc = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", "--protocol",
                             protocol, "--ids", ",".join(map(str, IDS)), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    return proc, proc.stdout.readline().strip()


READ_BYTES = 14 + 15                  # READ of 4 bytes: instruction, then status with data
RETURN_DELAY_S = 250 * 2e-6           # Return_Delay_Time 250 (factory), 2 us per unit


def wire_read_ms(baud: int) -> float:
    return (READ_BYTES * 10 / baud + RETURN_DELAY_S) * 1000.0


def read_round_trip(port, samples: int) -> tuple[list[float], int]:
    packet = dsdk.PacketHandler(2.0)
    address = tables.XL430_W250.registers["Present_Position"].address
    return timings(lambda: packet.read4ByteTxRx(port, 1, address)[1], samples)


def print_head(title: str, header: str) -> None:
    print(title)
    print(header)
    print("-" * len(header))


def wire_timing_report(samples: int, with_pty: bool) -> bool:
    print_head(f"\nwire timing: read4ByteTxRx of one XL430-W250 ({READ_BYTES} bytes + Return "
               f"Delay Time {RETURN_DELAY_S * 1e6:.0f} us), {samples} samples",
               f"{'baud':>8} {'wire':>7} {'port':<22} {'min':>7} {'median':>7} {'p95':>7} "
               f"{'failed':>6}   (ms)")
    honest = True
    for baud in (57600, 1_000_000):
        wire = wire_read_ms(baud)
        rows = []
        port = ports.dynamixel_port_handler(f"sim://?ids=1&baud={baud}&wire-timing=1")
        port.openPort()
        port.setBaudRate(baud)
        rows.append(("sim://?wire-timing=1", read_round_trip(port, samples)))
        port.closePort()
        if with_pty:
            proc, path = start_sim_port("dxl2", "--baud", str(baud))
            try:
                pty = dsdk.PortHandler(path)
                pty.openPort()
                pty.setBaudRate(baud)
                rows.append(("sim-port (pty)", read_round_trip(pty, samples)))
                pty.closePort()
            finally:
                proc.send_signal(signal.SIGTERM)
                proc.communicate(timeout=10)
        for name, measured in rows:
            values, failed = measured
            median, p95, _ = stats(measured)
            honest &= min(values) >= wire
            print(f"{baud:>8} {wire:7.3f} {name:<22} {min(values):7.3f} {median:7.3f} "
                  f"{p95:7.3f} {failed:6d}")
    print("never earlier than the wire: " + ("yes, on every row" if honest else
                                              "NO: some reply came before its bytes could"))
    return honest


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--no-pty", action="store_true", help="only sim://")
    parser.add_argument("--only-wire", action="store_true",
                        help="only the wire-timing round trips")
    args = parser.parse_args(argv)
    if args.only_wire:
        return 0 if wire_timing_report(args.samples, not args.no_pty) else 1

    print_head(f"servokin bench_bus: {args.samples} samples per transaction, ids {IDS}, "
               f"Python {sys.version.split()[0]}",
               f"{'protocol':8} {'transaction':20} {'bytes':>5} {'wire@1M':>8} "
               f"{'sim:// med':>10} {'p95':>6} {'pty med':>8} {'p95':>6} {'failed':>7}   (ms)")
    read_medians = {}
    for protocol, (url_handler, packet_handler, stock_handler, make) in PROTOCOLS.items():
        port = url_handler(f"sim://?protocol={protocol}&ids={','.join(map(str, IDS))}")
        port.openPort()
        packet = packet_handler()
        bus = port.ser.sim_bus
        sim_rows = []
        for name, call in make(port, packet):
            before = bus.bytes_in + bus.bytes_out
            call()
            nbytes = bus.bytes_in + bus.bytes_out - before
            sim_rows.append((name, nbytes, stats(timings(call, args.samples))))
        port.closePort()
        pty_rows = {}
        if not args.no_pty:
            proc, path = start_sim_port(protocol, "--wire-timing", "0")
            try:
                pty = stock_handler(path)
                pty.openPort()
                for name, call in make(pty, packet_handler()):
                    pty_rows[name] = stats(timings(call, args.samples))
                pty.closePort()
            finally:
                proc.send_signal(signal.SIGTERM)
                proc.communicate(timeout=10)
        for name, nbytes, (median, p95, failed) in sim_rows:
            wire = nbytes * 10 / WIRE_BPS * 1000.0
            pty_median, pty_p95, pty_failed = pty_rows.get(name, (float("nan"),) * 2 + (0,))
            print(f"{protocol:8} {name:20} {nbytes:5d} {wire:8.3f} {median:10.3f} {p95:6.3f} "
                  f"{pty_median:8.3f} {pty_p95:6.3f} {failed:3d}/{pty_failed:<3d}")
            if name.startswith("read "):
                read_medians[protocol] = median
    worst = max(read_medians.values())
    verdict = "meets" if worst <= READ_TARGET_MS else "MISSES"
    print("\nfailed: transactions that did not succeed, sim:// / pty (a pty reply that comes "
          "after the SDK's 34 ms window, e.g. when the serving process was not scheduled)")
    print(f"slowest single read through sim://: {worst:.3f} ms median; "
          f"{verdict} the target of {READ_TARGET_MS} ms")
    honest = wire_timing_report(min(args.samples, 300), not args.no_pty)
    return 0 if worst <= READ_TARGET_MS and honest else 1


if __name__ == "__main__":
    raise SystemExit(main())
