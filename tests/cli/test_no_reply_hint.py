"""The scan a 'no reply' hint suggests finds the servo, even when it speaks another protocol
than the calibration (Feetech servos, the default Dynamixel calibration): `scan --baud all`
alone looked only at the calibration's protocol and found nothing."""

from __future__ import annotations

import json
import re

from servokin.cli import main

FEETECH = "sim://?protocol=feetech"


def test_the_suggested_scan_finds_servos_of_another_protocol(capsys):
    assert main(["move", "2", "5.5", "2", "--port", FEETECH]) == 3
    err = capsys.readouterr().err
    suggested = re.search(r"`servokin (scan[^`]*)`", err)
    assert suggested, err
    argv = suggested.group(1).split() + ["--ids", "1-3", "--port", FEETECH, "--json"]
    assert main(argv) == 0
    found = json.loads(capsys.readouterr().out)["servos"]
    assert [(s["id"], s["protocol"]) for s in found] == [(1, "feetech"), (2, "feetech"),
                                                         (3, "feetech")]
