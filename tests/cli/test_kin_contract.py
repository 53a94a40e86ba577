"""`servokin fk` / `servokin ik` contracts beyond tests/test_cli_kin.py: every solver's JSON,
the 5-DOF arm, out-of-limits targets, and targets that argparse would read as options."""

from __future__ import annotations

import json
import math

import pytest

from helpers import IK_KEYS, run_cli

from kinematics.test_solvers import SO100_OUT_OF_LIMITS

def run(capsys, *argv):
    return run_cli(capsys, argv)


def test_fk_json_has_every_joint_and_tip_of_the_five_dof_arm(capsys):
    code, out, _ = run(capsys, "fk", "10", "20", "-30", "40", "0", "--arm",
                       "calibration/so100-arm.toml", "--json")
    data = json.loads(out)
    assert code == 0
    assert list(data["joints"]) == ["base_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch",
                                    "wrist_roll"]
    assert all(len(p) == 3 for p in data["joints"].values()) and len(data["tip"]) == 3
    assert data["tips"] == {"gripper": data["tip"]}
    assert data["joints"]["base_yaw"] == pytest.approx([0.0, 0.0, 55.0])


@pytest.mark.parametrize("solver", ["auto", "ccd", "jacobian", "pinv", "transpose", "dls"])
def test_ik_json_on_the_five_dof_arm(capsys, solver):
    code, out, _ = run(capsys, "ik", "150", "40", "120", "--arm", "calibration/so100-arm.toml",
                       "--solver", solver, "--json")
    data = json.loads(out)
    assert code == 0 and IK_KEYS <= set(data) and data["converged"] is True
    assert data["solver"] == ("dls" if solver == "auto" else solver)
    assert len(data["angles_deg"]) == 5 and data["error"] <= 0.5
    assert math.dist(data["tip"], data["target"]) == pytest.approx(data["error"])
    assert data["searches"] == data["restarts"] + 1


@pytest.mark.parametrize("solver", ["auto", "ccd", "dls"])
def test_ik_out_of_the_limits_names_the_nearest_point(capsys, solver):
    target = [str(v) for v in SO100_OUT_OF_LIMITS]
    code, out, err = run(capsys, "ik", *target, "--arm", "calibration/so100-arm.toml",
                         "--solver", solver)
    assert code == 1 and out == "" and "nearest reachable point" in err
    code, out, err = run(capsys, "ik", *target, "--arm", "calibration/so100-arm.toml",
                         "--solver", solver, "--json")
    data = json.loads(out)
    assert code == 1 and data["converged"] is False and data["reachable"] is False
    assert math.dist(data["nearest"], SO100_OUT_OF_LIMITS) == pytest.approx(104.6, abs=0.5)


def test_a_target_in_exponent_form_after_double_dash(capsys):
    code, out, err = run(capsys, "ik", "--json", "--", "-1e3", "5", "2")
    data = json.loads(out)
    assert code == 1 and data["target"] == [-1000.0, 5.0, 2.0] and data["reachable"] is False
    assert err.count("\n") == 1


def test_from_file_on_the_five_dof_arm(capsys, tmp_path):
    targets = tmp_path / "t.csv"
    targets.write_text("150,40,120\n" + ",".join(str(v) for v in SO100_OUT_OF_LIMITS) + "\n")
    code, out, err = run(capsys, "ik", "--from-file", str(targets), "--arm",
                         "calibration/so100-arm.toml")
    lines = out.splitlines()
    assert code == 1 and len(lines) == 2 and "1 of 2" in err
    assert lines[0].endswith("converged") and lines[1].endswith("out of reach")


def test_from_file_dash_reads_standard_input(capsys, monkeypatch):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("2.0,5.5,2.0\n# comment\n1.5 5.0 2.0\n"))
    code, out, _ = run(capsys, "ik", "--from-file", "-", "--json")
    lines = [json.loads(line) for line in out.splitlines()]
    assert code == 0 and [d["target"] for d in lines] == [[2.0, 5.5, 2.0], [1.5, 5.0, 2.0]]
    assert all(d["converged"] for d in lines)
