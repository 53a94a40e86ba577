"""``import servokin``: cheap, and every public name resolves."""

from __future__ import annotations

import json
import subprocess
import sys

import servokin

# What importing the package must not load: the vendor SDKs, the serial layer (a port), the
# terminal and plot toolkits, and the numeric stack the first real call brings in.
HEAVY = ("dynamixel_sdk", "scservo_sdk", "serial", "rich", "textual", "PySide6", "pyqtgraph",
         "numpy")


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport json, sys\n"
                          "print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True).stdout
    return set(json.loads(out.splitlines()[-1]))


def test_import_servokin_loads_nothing_heavy():
    loaded = _modules_after("import servokin")
    heavy = sorted(m for m in loaded if m.split(".")[0] in HEAVY)
    assert heavy == []
    assert sorted(m for m in loaded if m.startswith("servokin")) == ["servokin"]


def test_dir_lists_the_public_names_without_importing_them():
    loaded = _modules_after("import servokin\nnames = dir(servokin)\n"
                            "assert 'open_arm' in names and 'ArmController' in names, names")
    assert sorted(m for m in loaded if m.startswith("servokin")) == ["servokin"]


def test_a_real_call_loads_the_sdk_only_when_it_talks_to_servos():
    loaded = _modules_after("from servokin import open_arm, solve, load_arm\n"
                            "solve(load_arm('thesis-arm.toml'), (2.0, 5.5, 2.0))")
    assert "numpy" in loaded
    assert not [m for m in loaded if m.split(".")[0] in ("dynamixel_sdk", "scservo_sdk",
                                                         "rich", "textual", "PySide6")]


def test_every_name_in_all_resolves():
    import servokin.errors

    for name in servokin.__all__:
        assert getattr(servokin, name) is not None, name
    assert servokin.errors is servokin.errors
    from servokin import (ArmController, MoveReport, SolveResult, errors, load_arm,  # noqa: F401
                          load_calibration, open_arm, open_bus, solve)
    assert ArmController.__module__ == "servokin.controller"
    assert open_arm.__module__ == "servokin.api"
    assert errors.ServokinError is servokin.ServokinError
    assert set(servokin.__all__) <= set(dir(servokin))


def test_an_unknown_name_is_an_attribute_error():
    import pytest

    with pytest.raises(AttributeError, match="no attribute 'open_arms'"):
        servokin.open_arms  # noqa: B018
