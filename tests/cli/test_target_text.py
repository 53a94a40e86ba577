"""An out-of-reach message repeats the target as given: a huge coordinate does not turn the
others into 0."""

from __future__ import annotations

import pytest

from servokin.cli import main


@pytest.mark.parametrize("x,shown", [("1e20", "(1e+20, 1, 1)"), ("1e300", "(1e+300, 1, 1)")])
def test_the_target_is_repeated_as_given(x, shown, capsys):
    assert main(["ik", x, "1", "1"]) == 1
    assert f"target {shown} is out of reach" in capsys.readouterr().err


def test_rounding_residue_still_prints_as_zero():
    from servokin.kinematics.solve import _fmt

    assert _fmt((1.2, 6.4, 1.8369701987210297e-16)) == "(1.2, 6.4, 0)"
    assert _fmt((150.0, -3e-14, 20.0)) == "(150, 0, 20)"


def test_the_reach_hint_does_not_claim_the_limits_allow_the_whole_shell(capsys):
    # the shoulder point: 0 from the shoulder, which the elbow's 150 degree stop rules out
    assert main(["ik", "1.2", "6.4", "0"]) == 1
    err = capsys.readouterr().err
    assert "0.776 unit away" in err
    assert "within the joint limits" not in err and "before joint limits" in err
