"""A port that says its protocol (a ``sim://`` URL) chooses the calibration of that protocol
for the default arm, as it does for a named arm; a calibration of another protocol than the
port's is named as such (not blamed on power and cables)."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import run_cli
from servokin import open_arm
from servokin.api import load_arm_and_calibration
from servokin.errors import ConfigError
from servokin.sim.registry import BUSES


@pytest.mark.parametrize("port, protocol, name", [
    ("sim://?protocol=feetech", "feetech", "thesis-arm-sts3215.toml"),
    ("sim://?protocol=dxl2", "dxl2", "thesis-arm-xl430.toml"),
    ("mock://", "dxl2", "thesis-arm-xl430.toml"),
])
def test_the_default_arm_takes_the_ports_protocol(port, protocol, name):
    _, calibration = load_arm_and_calibration(port=port)
    assert calibration.protocol == protocol and Path(calibration.path).name == name


def test_open_arm_on_a_feetech_url_moves():
    with open_arm("sim://?protocol=feetech") as arm:
        assert arm.calibration.protocol == "feetech"
        assert arm.move_to((2.0, 5.5, 2.0)).reached


@pytest.mark.parametrize("port, calibration", [
    ("sim://?protocol=feetech", "thesis-arm-xl430.toml"),
    ("sim://?protocol=dxl1", None),                   # the thesis arm has no 1.0 calibration
])
def test_a_protocol_mismatch_is_named(port, calibration):
    with pytest.raises(ConfigError, match="the calibration is for dxl2 servos, but the port "):
        open_arm(port, calibration=calibration)


def test_the_cli_names_the_mismatch_too(capsys):
    code, _, err = run_cli(capsys, ["--port", "sim://?protocol=feetech", "--calibration",
                                    "thesis-arm-xl430.toml", "move", "2", "5.5", "2"])
    assert code == 2 and "serves feetech ones" in err and "power" not in err


def test_a_named_bus_speaks_what_its_servos_speak():
    from servokin import servos as tables
    from servokin.sim.bus import SimBus
    from servokin.sim.servo import SimServo

    BUSES.add("feetech-arm", SimBus("feetech", [SimServo(tables.model("STS3215"), i)
                                                for i in (1, 2, 3)]))
    try:
        _, calibration = load_arm_and_calibration(port="sim://feetech-arm")
        assert calibration.protocol == "feetech"
    finally:
        BUSES.remove("feetech-arm")


def test_the_checkouts_own_arm_takes_the_shipped_default(tmp_path, monkeypatch):
    # installed without -e and run in the source checkout, "calibration/thesis-arm.toml" is
    # the checkout's copy, not the installed one: `servokin demo` asked which calibration
    # went with it (the README's first command failed in CI). A copy elsewhere is the user's
    # own arm and still asks (test_open_arm.py).
    import servokin.api as api
    from servokin import resources
    from servokin.resources import shipped_dir

    installed = tmp_path / "site" / "_calibration"
    checkout = tmp_path / "checkout"
    elsewhere = tmp_path / "mine" / "calibration"
    for folder in (installed, checkout / "calibration", elsewhere):
        folder.mkdir(parents=True)
        for name in ("thesis-arm.toml", "thesis-arm-xl430.toml", "thesis-arm-sts3215.toml"):
            (folder / name).write_bytes((shipped_dir() / name).read_bytes())
    (checkout / "servokin").mkdir()
    for name in ("__init__.py", "resources.py"):
        (checkout / "servokin" / name).write_text("")
    monkeypatch.setattr(resources, "shipped_dir", lambda: installed)
    chosen = api.calibration_for_arm(checkout / "calibration" / "thesis-arm.toml")
    assert chosen == checkout / "calibration" / "thesis-arm-xl430.toml"
    with pytest.raises(ConfigError, match="which calibration goes with this arm"):
        api.calibration_for_arm(elsewhere / "thesis-arm.toml")
