"""The scan a 'no reply' hint suggests finds the servo, even when it speaks another protocol
than the calibration (Feetech servos, the default Dynamixel calibration): `scan --baud all`
alone looked only at the calibration's protocol and found nothing.

The Feetech servos are served on a pty, as a real adapter would carry them: a port that does
not say its protocol (a ``sim://?protocol=feetech`` URL says it, and then the arm's Feetech
calibration is chosen)."""

from __future__ import annotations

import json
import re
import sys

import pytest

from buses.test_stale_replies import served
from servokin.cli import main
from servokin.sim.options import build_bus, from_pairs

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="pseudo-terminals as used here are Linux-only")


@pytest.fixture
def FEETECH():
    with served(build_bus(from_pairs({"protocol": "feetech", "ids": "1,2,3"}))) as path:
        yield path


def test_the_suggested_scan_finds_servos_of_another_protocol(capsys, FEETECH):
    assert main(["move", "2", "5.5", "2", "--port", FEETECH]) == 3
    err = capsys.readouterr().err
    suggested = re.search(r"`servokin (scan[^`]*)`", err)
    assert suggested, err
    argv = suggested.group(1).split() + ["--ids", "1-3", "--port", FEETECH, "--json"]
    assert main(argv) == 0
    found = json.loads(capsys.readouterr().out)["servos"]
    assert [(s["id"], s["protocol"]) for s in found] == [(1, "feetech"), (2, "feetech"),
                                                         (3, "feetech")]
