"""sim-port given --calibration or --arm starts its servos at the arm's rest pose (as mock://
does), and at the centre tick otherwise."""

from __future__ import annotations

import pytest

from servokin.cli import build_parser
from servokin.cli.simport import _from_arm, options_from_args
from servokin.errors import UsageError
from servokin.sim.options import build_bus


def _servos(*argv):
    args = build_parser().parse_args(["sim-port", *argv])
    args.position = None
    _from_arm(args)
    bus = build_bus(options_from_args(args))
    return {s.id: s.position for s in bus.servos}


def test_with_a_calibration_the_servos_rest_where_the_arm_rests():
    # the thesis arm rests at 0, 0, 0; its elbow's zero tick is 1024, not the centre
    assert _servos("--protocol", "dxl2", "--calibration", "thesis-arm-xl430.toml") == {
        1: 2048, 2: 2048, 3: 1024}


def test_without_an_arm_the_servos_are_at_their_centre_tick():
    assert _servos("--protocol", "dxl2") == {1: 2048, 2: 2048, 3: 2048}


def test_explicit_ids_win_over_the_calibration():
    args = build_parser().parse_args(["sim-port", "--protocol", "dxl2", "--calibration",
                                      "thesis-arm-xl430.toml", "--ids", "1,4"])
    args.position = None
    _from_arm(args)
    assert args.position is None and args.ids == "1,4"


def test_a_calibration_of_another_protocol_is_refused():
    with pytest.raises(UsageError, match="speak dxl2"):
        _servos("--protocol", "feetech", "--calibration", "thesis-arm-xl430.toml")
