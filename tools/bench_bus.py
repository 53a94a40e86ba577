"""Time per transaction of the unmodified SDKs through the simulated bus.

For each protocol and transaction, prints the median and 95th percentile wall time through
``sim://`` (in-process, synchronous) and through ``servokin sim-port`` (a pseudo-terminal
served by another process), beside the time the same bytes (request + replies) take on the
wire at 1 Mbps (10 bits per byte, no return delay). Target: a read through sim:// takes at
most 0.1 ms (median), so tests of whole control loops stay fast.

    .venv/bin/python tools/bench_bus.py [--samples N] [--no-pty]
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


def start_sim_port(protocol: str):
    proc = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", "--protocol",
                             protocol, "--ids", ",".join(map(str, IDS))],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    return proc, proc.stdout.readline().strip()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--no-pty", action="store_true", help="only sim://")
    args = parser.parse_args(argv)

    print(f"servokin bench_bus: {args.samples} samples per transaction, ids {IDS}, "
          f"Python {sys.version.split()[0]}")
    header = (f"{'protocol':8} {'transaction':20} {'bytes':>5} {'wire@1M':>8} "
              f"{'sim:// med':>10} {'p95':>6} {'pty med':>8} {'p95':>6} {'failed':>7}   (ms)")
    print(header)
    print("-" * len(header))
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
            proc, path = start_sim_port(protocol)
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
    return 0 if worst <= READ_TARGET_MS else 1


if __name__ == "__main__":
    raise SystemExit(main())
