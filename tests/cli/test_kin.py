"""`servokin fk` and `servokin ik`: output, JSON contract, exit codes."""

from __future__ import annotations

import json

import pytest

from helpers import IK_KEYS, run_cli


def run(capsys, *argv):
    return run_cli(capsys, argv)


def test_fk_json(capsys):
    code, out, _ = run(capsys, "fk", "30", "0", "45", "--json")
    data = json.loads(out)
    assert code == 0
    assert data["tip"] == pytest.approx([1.2, 4.2011113, 1.6872667])
    assert set(data["joints"]) == {"shoulder_ud", "shoulder_lr", "elbow"}
    assert data["joints"]["elbow"] == pytest.approx([1.2, 5.65, 1.2990381])


def test_fk_text_and_global_options_before_the_command(capsys):
    code, out, _ = run(capsys, "--arm", "calibration/upper-body.toml", "fk", "0", "0", "0",
                       "0", "0", "-30")
    assert code == 0
    assert "left_hand" in out and "right_hand" in out and "°" in out


def test_fk_wrong_count(capsys):
    code, _, err = run(capsys, "fk", "1", "2")
    assert code == 2 and err.startswith("servokin: error: fk needs 3 joint values")


def test_ik_quick_start_text(capsys):
    code, out, _ = run(capsys, "ik", "2.0", "5.5", "2.0")
    assert code == 0
    assert out.startswith("hand reached (2.000, 5.500, 2.000)")
    assert "shoulder_ud" in out and "-17.726°" in out


@pytest.mark.parametrize("solver", ["auto", "analytic", "ccd", "jacobian", "pinv", "transpose",
                                    "dls"])
def test_ik_json_contract(capsys, solver):
    code, out, _ = run(capsys, "ik", "2.0", "5.5", "2.0", "--solver", solver, "--json")
    data = json.loads(out)
    assert IK_KEYS <= set(data)
    assert code == 0 and data["converged"] is True
    assert data["solver"] == ("analytic" if solver == "auto" else solver)
    assert data["target"] == [2.0, 5.5, 2.0] and len(data["angles_deg"]) == 3
    assert data["error"] <= 0.01


def test_ik_options(capsys):
    code, out, _ = run(capsys, "ik", "2.0", "5.5", "2.0", "--solver", "jacobian", "--gain",
                       "0.2", "--start", "0", "0", "60", "--tol", "0.001", "--json", "--path")
    data = json.loads(out)
    assert code == 0 and data["error"] <= 0.001
    assert data["path_deg"][0] == pytest.approx([0.0, 0.0, 60.0])
    assert len(data["path_deg"]) == data["iterations"] + 1


def test_ik_one_step_is_not_converged(capsys):
    code, out, _ = run(capsys, "ik", "2.0", "5.5", "2.0", "--solver", "ccd", "--max-iter", "1",
                       "--json")
    data = json.loads(out)
    assert code == 1 and data["converged"] is False and data["iterations"] == 1


def test_ik_unreachable(capsys):
    code, out, err = run(capsys, "ik", "9", "9", "9")
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and "nearest reachable point" in err
    code, out, err = run(capsys, "ik", "9", "9", "9", "--json")
    data = json.loads(out)
    assert code == 1 and data["converged"] is False and data["reachable"] is False
    assert data["nearest"] == pytest.approx([3.1196, 7.0399, 2.2149], abs=1e-3)
    code, out, err = run(capsys, "ik", "9", "9", "9", "--best-effort")
    assert code == 1 and "did NOT reach" in out


@pytest.mark.parametrize("argv", [["ik", "nan", "1", "1"], ["ik", "1", "2"], ["ik"],
                                  ["ik", "1", "2", "3", "--start", "1"],
                                  ["ik", "1", "2", "3", "--arm", "missing.toml"]])
def test_ik_bad_input_is_one_line_exit_2(capsys, argv):
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and err.startswith("servokin: error:")


def test_ik_from_file(capsys, tmp_path):
    targets = tmp_path / "targets.csv"
    targets.write_text("# x, y, z\n2.0, 5.5, 2.0\n\n1.5 5.0 2.0\n9,9,9\n")
    code, out, err = run(capsys, "ik", "--from-file", str(targets), "--json")
    lines = [json.loads(line) for line in out.splitlines()]
    assert [d["converged"] for d in lines] == [True, True, False]
    assert lines[2]["reachable"] is False
    assert code == 1 and "1 of 3" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2,3\n1,2\n")
    code, _, err = run(capsys, "ik", "--from-file", str(bad))
    assert code == 2 and "line 2" in err


def test_ik_five_dof_arm(capsys):
    code, out, _ = run(capsys, "ik", "150", "40", "120", "--arm", "calibration/so100-arm.toml",
                       "--json")
    data = json.loads(out)
    assert code == 0 and data["solver"] == "dls" and len(data["angles_deg"]) == 5
