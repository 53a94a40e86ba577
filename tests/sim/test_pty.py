"""``servokin sim-port`` in a subprocess, opened by the unmodified SDKs by its device path."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import time

import dynamixel_sdk as dsdk
import pytest
import scservo_sdk as ssdk
import serial

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="pseudo-terminals as used here are Linux-only")


@pytest.fixture(autouse=True)
def pty_timeouts(monkeypatch):
    """SDK timeouts of about 100 ms (2 x 50 + 2): each reply here comes from another process,
    the sim-port, which a busy machine may not run for a while. The 18 ms of LATENCY_TIMER 8
    were not enough: a present servo's ping timed out with two busy loops beside the tests.
    A missing servo costs the whole timeout; there are three such checks."""
    import dynamixel_sdk.port_handler
    import scservo_sdk.port_handler

    monkeypatch.setattr(dynamixel_sdk.port_handler, "LATENCY_TIMER", 50)
    monkeypatch.setattr(scservo_sdk.port_handler, "LATENCY_TIMER", 50)


@contextlib.contextmanager
def sim_port(*args: str):
    """Start ``servokin sim-port ARGS``; yield (process, device path); always clean up."""
    proc = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), (path, proc.stderr.read() if proc.poll() else "")
        yield proc, path
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=10)


def stop(proc, sig) -> tuple[int, str]:
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=10)
    return proc.returncode, err


def test_dynamixel_sdk_through_the_pty(pty_timeouts):
    with sim_port("--protocol", "dxl2", "--ids", "1,2,3") as (proc, path):
        port = dsdk.PortHandler(path)                     # the stock handler: a device path
        assert port.openPort()
        packet = dsdk.PacketHandler(2.0)
        assert packet.ping(port, 2) == (1060, 0, 0)
        assert packet.ping(port, 4)[1] == dsdk.COMM_RX_TIMEOUT
        assert packet.write1ByteTxRx(port, 3, 65, 1) == (0, 0)
        assert packet.read1ByteTxRx(port, 3, 65) == (1, 0, 0)
        reader = dsdk.GroupSyncRead(port, packet, 132, 4)
        for servo_id in (1, 2, 3):
            reader.addParam(servo_id)
        assert reader.txRxPacket() == 0
        assert reader.fastSyncRead() == 0
        assert [reader.getData(i, 132, 4) for i in (1, 2, 3)] == [2048] * 3
        found, result = packet.broadcastPing(port)
        assert result == 0 and sorted(found) == [1, 2, 3]
        port.closePort()
        code, err = stop(proc, signal.SIGINT)
    assert code == 0
    assert "stopped" in err and "transactions" in err


def test_feetech_and_protocol_1_through_the_pty():
    with sim_port("--protocol", "feetech", "--ids", "5") as (proc, path):
        port = ssdk.PortHandler(path)
        assert port.openPort()
        assert ssdk.PacketHandler(0).ping(port, 5) == (777, 0, 0)
        port.closePort()
        assert stop(proc, signal.SIGTERM)[0] == 0
    with sim_port("--protocol", "dxl1") as (proc, path):
        port = dsdk.PortHandler(path)
        assert port.openPort()
        assert dsdk.PacketHandler(1.0).ping(port, 1) == (12, 0, 0)
        port.closePort()
        assert stop(proc, signal.SIGTERM)[0] == 0


def test_baud_mismatch_is_seen_through_the_pty(pty_timeouts):
    with sim_port("--protocol", "dxl2", "--ids", "1", "--baud", "factory") as (proc, path):
        port = dsdk.PortHandler(path)
        assert port.openPort()                            # 1 Mbps
        packet = dsdk.PacketHandler(2.0)
        assert packet.ping(port, 1)[1] == dsdk.COMM_RX_TIMEOUT
        assert port.setBaudRate(57600)                    # the factory rate of an XL430
        assert packet.ping(port, 1) == (1060, 0, 0)
        port.closePort()
        assert stop(proc, signal.SIGTERM)[0] == 0


def test_faults_through_the_pty_and_the_counts_at_exit(pty_timeouts):
    args = ("--protocol", "dxl2", "--drop", "1", "--seed", "4", "--hw-error", "2:overload")
    with sim_port(*args) as (proc, path):
        port = dsdk.PortHandler(path)
        assert port.openPort()
        packet = dsdk.PacketHandler(2.0)
        assert packet.ping(port, 1)[1] == dsdk.COMM_RX_TIMEOUT
        port.closePort()
        code, err = stop(proc, signal.SIGINT)
    assert code == 0
    assert "drop 1" in err and "hw-error 1" in err and "seed 4" in err


def test_unplug_through_the_pty():
    with sim_port("--protocol", "dxl2", "--unplug-after", "2") as (proc, path):
        port = dsdk.PortHandler(path)
        assert port.openPort()
        packet = dsdk.PacketHandler(2.0)
        assert packet.ping(port, 1)[1] == 0
        assert packet.ping(port, 1)[1] == 0
        with pytest.raises(serial.SerialException):
            for _ in range(50):                   # the plug is pulled 20 ms after the reply
                port.is_using = False             # (the SDK's sticky flag)
                packet.ping(port, 1)
        code, err = stop(proc, signal.SIGTERM)
    assert code == 0 and "unplugged after 2 transactions" in err


def test_bad_options_exit_2_without_a_path():
    out = subprocess.run([sys.executable, "-m", "servokin", "sim-port", "--protocol", "dxl2",
                          "--ids", "1,2", "--model", "AX-12A"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    assert out.stdout == ""
    assert out.stderr.startswith("servokin: error: --model: AX-12A speaks dxl1")
    missing = subprocess.run([sys.executable, "-m", "servokin", "sim-port"],
                             capture_output=True, text=True, timeout=30)
    assert missing.returncode == 2 and "--protocol" in missing.stderr



def _stopped_transactions(err: str) -> int:
    """The transaction count of sim-port's last line ("stopped; N transactions; ...")."""
    return int(err.rsplit("stopped; ", 1)[1].split(" transactions", 1)[0])


def test_the_bridge_takes_bytes_off_the_pty_while_its_serving_loop_is_busy():
    """A client that flushes its unsent output (reset_output_buffer: tcflush TCOFLUSH) before
    each packet, as one common library does, sends reply-less packets (sync writes, broadcast
    writes) while nobody calls serve_once (a busy serving loop). The bridge's reader still takes
    every packet off the pty as it comes, so no flush discards one: all 300 reach the servos.
    (Without the reader the pty's buffers fill after about 4 kB and the flushes discard the
    rest.)"""
    from servokin.sim.options import build_bus, from_pairs
    from servokin.sim.ptybridge import PtyBridge

    bus = build_bus(from_pairs({"protocol": "dxl2", "ids": "1,2,3"}))
    sent = 300
    with PtyBridge(bus) as bridge:
        port = dsdk.PortHandler(bridge.path)
        assert port.openPort()
        packet = dsdk.PacketHandler(2.0)
        writer = dsdk.GroupSyncWrite(port, packet, 116, 4)       # Goal_Position
        written = 0
        deadline = time.monotonic() + 5.0         # the kernel moves the bytes to the master
        for k in range(sent):
            port.ser.reset_output_buffer()
            if k % 2:
                writer.clearParam()
                for servo_id in (1, 2, 3):
                    writer.addParam(servo_id, list((1000 + k).to_bytes(4, "little")))
                assert writer.txPacket() == dsdk.COMM_SUCCESS
                written += 14 + 3 * 5
            else:
                assert packet.write1ByteTxOnly(port, dsdk.BROADCAST_ID, 65, k % 4 // 2) == 0
                written += 13
            while bridge.bytes_taken < written and time.monotonic() < deadline:
                time.sleep(0.0005)
        assert bridge.bytes_taken == written
        bridge.drain()
        port.closePort()
    assert bus.transactions == sent
    assert [bus.servo(i).goal for i in (1, 2, 3)] == [1000 + sent - 1] * 3

