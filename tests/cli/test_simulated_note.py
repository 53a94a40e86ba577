"""Every moving command's result says when it ran on the simulator (``mock://``,
``sim://``), in words and in JSON (``"simulated": true``), so that a newcomer who forgot
``--port`` with a real arm plugged in does not read "arrived" as the real arm's."""

from __future__ import annotations

import json

import pytest

import servokin.workflows.simulated_hand as simhand
from helpers import run_cli

NOTE = "on the simulator (mock://), not a real arm"

MOVING = [
    ["move", "2", "5.5", "2"],
    ["move", "2", "5.5", "2", "--line"],
    ["joints", "10", "10", "40"],
    ["path", "thesis-rectangle.csv", "--speed-units-s", "2"],
    ["play", "thesis-arm-walk.keyframes.toml", "--speed", "300"],
    ["--arm", "so101-arm.toml", "gripper", "open"],
    ["mirror", "--leader", "mock://", "--duration", "0.3"],
    ["demo", "--targets", "3"],
]


@pytest.fixture(autouse=True)
def quick_hand(monkeypatch):
    monkeypatch.setattr(simhand, "HAND_SPEED_DEG_S", 2000.0)


@pytest.mark.parametrize("argv", MOVING, ids=lambda a: " ".join(a[:2]))
def test_the_result_says_it_ran_on_the_simulator(capsys, argv):
    code, out, err = run_cli(capsys, argv)
    assert code == 0, err
    assert NOTE in out.strip().splitlines()[-1]


@pytest.mark.parametrize("argv", MOVING, ids=lambda a: " ".join(a[:2]))
def test_the_json_result_says_simulated(capsys, argv):
    code, out, err = run_cli(capsys, [*argv, "--json"])
    assert code == 0, err
    assert json.loads(out.strip().splitlines()[-1])["simulated"] is True


def test_sim_urls_say_so_too_and_real_ports_say_nothing():
    from servokin.cli.output import simulated_note

    assert simulated_note("sim://?protocol=feetech") == \
        "; on the simulator (sim://), not a real arm"
    assert simulated_note("/dev/ttyUSB0") == "" and simulated_note("socket://host:1") == ""
