"""``servokin demo`` end to end on the simulated arm (mock:// and sim://), kept short with
--targets and a high --speed."""

from __future__ import annotations

import re

import pytest

from helpers import json_lines

FAST = ("--targets", "3", "--speed", "360")
ROW = re.compile(r"^\s*(\d+)\s+(ccd|jacobian)\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+"
                 r"\((-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\)\s+([\d.]+)\s*(.*)$")


def rows_of(out: str):
    return [m.groups() for m in map(ROW.match, out.splitlines()) if m]


def test_text_prints_one_row_per_target_and_solver_then_the_comparison(run_cli):
    code, out, err = run_cli("demo", *FAST)
    assert code == 0, err
    rows = rows_of(out)
    assert [(int(r[0]), r[1]) for r in rows] == [
        (1, "ccd"), (1, "jacobian"), (2, "ccd"), (2, "jacobian"), (3, "ccd"), (3, "jacobian")]
    for r in rows:
        assert int(r[2]) >= 1              # iterations
        assert float(r[3]) <= 0.011        # the solver's error
        assert float(r[8]) < 0.03          # the servos' tip to the target
        assert r[9] == ""                  # no complaint
    header = out.splitlines()[2]
    for column in ("solver", "iter", "error", "ms", "achieved tip", "tip error"):
        assert column in header
    tail = out[out.index("comparison"):]
    assert re.search(r"^ccd\s+3/3\s", tail, re.M)
    assert re.search(r"^jacobian\s+3/3\s", tail, re.M)
    assert "needed the fewest iterations" in tail
    assert "the arm is left holding its position" in tail


def test_json_rows_and_summary(run_cli):
    code, out, err = run_cli("demo", *FAST, "--json", "--solvers", "ccd,dls")
    assert code == 0, err
    lines = json_lines(out)
    rows = [x for x in lines if x["type"] == "row"]
    summary = lines[-1]
    assert summary["type"] == "summary" and len(lines) == len(rows) + 1
    assert [(r["index"], r["solver"]) for r in rows] == [
        (i, s) for i in (1, 2, 3) for s in ("ccd", "dls")]
    for r in rows:
        assert set(r) >= {"target", "solver", "iterations", "error", "time_ms", "achieved",
                          "achieved_error", "converged", "angles_deg"}
        assert r["converged"] and r["achieved_error"] < 0.03
    assert summary["targets"] == 3 and summary["rows"] == 6
    assert set(summary["solvers"]) == {"ccd", "dls"}
    assert summary["solvers"]["ccd"]["converged"] == 3
    assert summary["left"] == "holding its position" and summary["interrupted"] is False


def test_not_converging_is_exit_code_1_and_the_row_says_so(run_cli):
    code, out, _ = run_cli("demo", *FAST, "--max-iter", "1", "--solvers", "jacobian")
    assert code == 1
    rows = rows_of(out)
    assert len(rows) == 3
    assert all("not converged, arm stays" in r[9] for r in rows)
    assert re.search(r"^jacobian\s+0/3\s", out, re.M)
    assert "with its torque off" in out   # nothing moved, so torque never came on


@pytest.mark.parametrize("argv, words", [
    (("--solvers", "ccd,warp"), "warp is not a solver"),
    (("--solvers", "ccd,ccd"), "names a solver twice"),
    (("--tip", "nose"), "no end effector 'nose'"),
    (("--save-plot", "demo.jpg"), "demo.jpg"),
    (("--targets", "2"), "at least 3 targets"),
])
def test_bad_options_are_one_clear_error_with_exit_code_2(run_cli, argv, words):
    code, out, err = run_cli("demo", *FAST, *argv)
    assert code == 2
    assert words in err and err.count("\n") == 1
    assert rows_of(out) == []


@pytest.mark.parametrize("value", ["0", "-4", "x"])
def test_too_few_targets_is_refused_by_the_parser(run_cli, value):
    with pytest.raises(SystemExit) as info:
        run_cli("demo", "--targets", value)
    assert info.value.code == 2


@pytest.mark.parametrize("port, calibration", [
    ("sim://?protocol=dxl2", "thesis-arm-xl430.toml"),
    ("sim://?protocol=feetech", "thesis-arm-sts3215.toml"),
])
def test_runs_on_the_byte_level_simulator_through_the_sdk(run_cli, port, calibration):
    code, out, err = run_cli("--port", port, "--calibration", calibration, "demo", *FAST)
    assert code == 0, err
    assert len(rows_of(out)) == 6
    assert port in out.splitlines()[0]


def test_help_text(capsys):
    from servokin.cli import main

    with pytest.raises(SystemExit) as info:
        main(["demo", "--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0
    assert "example:" in out and "servokin demo --targets" in out
    assert "--save-plot" in out and "--json" in out


def test_ctrl_c_leaves_the_arm_holding_and_reports_the_interruption(run_cli, monkeypatch):
    import servokin.workflows.demo as demo

    real = demo.run_demo

    def interrupted(controller, targets, **kw):
        on_row = kw["on_row"]

        def stop_after_two(row):
            on_row(row)
            if row.index == 1 and row.solver == "jacobian":
                raise KeyboardInterrupt
        kw["on_row"] = stop_after_two
        return real(controller, targets, **kw)

    monkeypatch.setattr(demo, "run_demo", interrupted)
    code, out, err = run_cli("demo", *FAST)
    assert code == 130
    assert len(rows_of(out)) == 2
    assert "interrupted after 2 of 6 solves" in out
    assert "the arm is left holding its position" in out
    assert "interrupted" in err
