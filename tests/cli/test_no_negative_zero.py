"""Points and angles in the commands' text: no '-0.00' for a value that rounds to zero."""

from __future__ import annotations

from servokin.cli.output import fmt_angles, fmt_point


def test_a_value_that_rounds_to_zero_has_no_sign():
    assert fmt_point((-0.0001, -1.5, -0.0)) == "(0.000, -1.500, 0.000)"
    assert fmt_angles(["wrist_roll", "elbow"], [-0.004, -12.345]) == \
        "wrist_roll 0.00°, elbow -12.35°"


def test_non_finite_values_keep_their_sign():
    assert fmt_point((float("nan"), float("-inf"), -2.0)) == "(nan, -inf, -2.000)"
