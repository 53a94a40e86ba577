"""``servokin play --loop`` rides out an adapter that is pulled and plugged back in."""

from __future__ import annotations

import threading
import time

from servokin import servos as tables
from servokin.sim import BUSES, FaultConfig, SimBus, SimServo

from helpers import run_cli

TINY = ('joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\npose_deg = [3, 0, 93]\n'
        '[[keyframes]]\npose_deg = [0, 2, 91]\n')


def test_play_waits_for_the_adapter_and_goes_on(capsys, tmp_path):
    sim = SimBus("dxl2", [SimServo(tables.XL430_W250, i, baud=1_000_000) for i in (1, 2, 3)],
                 faults=FaultConfig(unplug_after=60))
    BUSES.add("replug", sim)
    frames = tmp_path / "tiny.toml"
    frames.write_text(TINY)

    def plug_back():
        while not sim.unplugged:
            time.sleep(0.01)
        time.sleep(0.7)                      # away for a while
        sim.plug_in()

    helper = threading.Thread(target=plug_back, daemon=True)
    helper.start()
    try:
        code, out, err = run_cli(capsys, ["--port", "sim://replug", "--calibration",
                                          "calibration/thesis-arm-xl430.toml", "play",
                                          str(frames), "--loop", "6", "--speed", "120"])
    finally:
        helper.join(timeout=5)
        BUSES.reset()
    assert code == 0, err
    assert "adapter gone, waiting" in out and "reconnected" in out
    assert out.index("adapter gone") < out.index("reconnected")
    assert sim.counts["unplug"] == 1
    assert all(servo.torque for servo in sim.servos)        # holding at the end
