"""``servokin arm show``/``arm convert`` and ``--arm FILE.urdf`` on the commands."""

from __future__ import annotations

import json
import math
import random

import numpy as np
import pytest

from servokin.kinematics import Arm, load_arm
from servokin.kinematics.urdf import parse_urdf

from helpers import run_cli
from kinematics.test_urdf import MIMIC, TILTED, reference_link_frames


@pytest.mark.parametrize("name, text", [("tilted", TILTED), ("mimic", MIMIC)])
def test_convert_round_trips_the_forward_kinematics(tmp_path, capsys, name, text):
    urdf = tmp_path / f"{name}.urdf"
    urdf.write_text(text)
    out = tmp_path / f"{name}.toml"
    code, stdout, _ = run_cli(capsys, ["arm", "convert", str(urdf), "-o", str(out)])
    assert code == 0 and str(out) in stdout
    original, converted = load_arm(urdf), load_arm(out)
    assert converted.joint_names == original.joint_names
    assert converted.tips == original.tips and converted.default_tip == original.default_tip
    rng = random.Random(7)
    for _ in range(30):
        q = [rng.uniform(lo, hi) for lo, hi in original.limits_rad]
        a, b = original.fk(q), converted.fk(q)
        for tip in original.tips:
            assert math.dist(a.tips[tip], b.tips[tip]) < 1e-12
        # and both agree with the independent reading of the XML
        frames = reference_link_frames(text, dict(zip(original.joint_names, q)))
        for tip in converted.tips:
            np.testing.assert_allclose(b.tips[tip], frames[tip][:3, 3], atol=1e-12)


def test_convert_round_trips_the_so101(tmp_path, capsys):
    out = tmp_path / "so101.toml"
    assert run_cli(capsys, ["arm", "convert", "calibration/so101-arm.toml", "-o", str(out)])[0] == 0
    original, converted = load_arm("calibration/so101-arm.toml"), load_arm(out)
    assert (converted.tools, converted.tolerance) == (("gripper",), 0.0005)
    rng = random.Random(1)
    worst = 0.0
    for _ in range(200):
        q = [rng.uniform(lo, hi) for lo, hi in original.limits_rad]
        a, b = original.fk(q), converted.fk(q)
        worst = max(worst, *(math.dist(a.tips[t], b.tips[t]) for t in original.tips))
    assert worst < 1e-12


def test_convert_without_output_prints_and_never_overwrites(tmp_path, capsys):
    code, stdout, _ = run_cli(capsys, ["arm", "convert", "so101.urdf"])
    assert code == 0 and stdout.startswith("# so101: converted by `servokin arm convert`")
    out = tmp_path / "keep.toml"
    out.write_text("mine\n")
    code, _, err = run_cli(capsys, ["arm", "convert", "so101.urdf", "-o", str(out)])
    assert code == 2 and "exists; nothing was written" in err and "--force" in err
    assert out.read_text() == "mine\n"
    assert run_cli(capsys, ["arm", "convert", "so101.urdf", "-o", str(out), "--force"])[0] == 0
    assert load_arm(out).joint_names[0] == "shoulder_pan"


def test_show_json_for_a_urdf_arm(capsys):
    code, stdout, _ = run_cli(capsys, ["--arm", "so101-arm.toml", "arm", "show", "--json"])
    assert code == 0
    data = json.loads(stdout)
    assert data["default_tip"] == "gripper_frame_link" and data["units"] == "m"
    assert [j["name"] for j in data["joints"]] == ["shoulder_pan", "shoulder_lift",
                                                   "elbow_flex", "wrist_flex", "wrist_roll",
                                                   "gripper"]
    gripper = data["joints"][-1]
    assert gripper["tool"] and gripper["kind"] == "revolute"
    assert gripper["limits"] == pytest.approx([-10.0, 100.0], abs=1e-3)
    tips = {t["name"]: t for t in data["tips"]}
    assert tips["gripper_frame_link"]["chain"] == [j["name"] for j in data["joints"][:5]]
    assert 0.3 < tips["gripper_frame_link"]["reach"] < 0.6


def test_show_text_for_every_shipped_arm(capsys):
    for name in ("thesis-arm.toml", "so100-arm.toml", "upper-body.toml", "so101-arm.toml",
                 "so101.urdf"):
        code, stdout, _ = run_cli(capsys, ["arm", "show", name])
        assert code == 0, name
        assert "joints (" in stdout and "tips (" in stdout


def test_show_says_why_a_tip_behind_a_mimic_has_no_chain(tmp_path, capsys):
    urdf = tmp_path / "m.urdf"
    urdf.write_text(MIMIC)
    code, stdout, _ = run_cli(capsys, ["arm", "show", str(urdf)])
    assert code == 0
    assert "right" in stdout and "mimic" in stdout and "follows finger_l x -1 + 0.001" in stdout


def test_arm_without_an_action_is_bad_input(capsys):
    code, _, err = run_cli(capsys, ["arm"])
    assert code == 2 and "show or convert" in err


def test_a_malformed_urdf_is_one_line_and_exit_2_on_any_command(tmp_path, capsys):
    bad = tmp_path / "bad.urdf"
    # (a joint without <axis> is not malformed: it turns about x, the specification's default)
    bad.write_text(TILTED.replace('<axis xyz="1 2 2"/>', '<axis xyz="0 0 0"/>'))
    for argv in (["fk", "0", "0", "0", "0"], ["ik", "0.1", "0", "0.1"], ["arm", "show"],
                 ["move", "0.1", "0", "0.1"]):
        code, _, err = run_cli(capsys, ["--arm", str(bad), *argv])
        assert code == 2, argv
        assert err.strip().count("\n") == 0
        assert f"{bad}: joint \"j2\" <axis>: must not be the zero vector" in err


def test_fk_and_ik_take_a_link_as_tip(capsys):
    code, stdout, _ = run_cli(capsys, ["--arm", "so101.urdf", "fk", "10", "20", "-30", "40",
                                       "0", "0", "--tip", "wrist_link", "--json"])
    assert code == 0
    fk = json.loads(stdout)
    assert fk["tip_name"] == "wrist_link" and fk["tip"] == fk["tips"]["wrist_link"]
    x, y, z = fk["tip"]
    code, stdout, _ = run_cli(capsys, ["--arm", "so101.urdf", "ik", str(x), str(y), str(z),
                                       "--tip", "wrist_link", "--json"])
    assert code == 0
    ik = json.loads(stdout)
    assert ik["tip_name"] == "wrist_link"
    assert ik["joint_names"] == ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex"]
    assert len(ik["angles_deg"]) == 4 and ik["converged"]
    code, _, err = run_cli(capsys, ["--arm", "so101.urdf", "fk", "0", "0", "0", "0", "0", "0",
                                    "--tip", "nowhere"])
    assert code == 2 and "nowhere" in err


def test_ik_without_tip_uses_the_arm_files_default(capsys):
    arm = load_arm("so101-arm.toml")
    target = arm.fk([0.1, 0.2, 0.3, -0.2, 0.0, 0.5]).tip
    code, stdout, _ = run_cli(capsys, ["--arm", "so101-arm.toml", "ik",
                                       *(repr(v) for v in target), "--json"])
    result = json.loads(stdout)
    assert code == 0 and result["tip_name"] == "gripper_frame_link"
    assert "gripper" not in result["joint_names"]


def test_move_on_the_simulated_so101_reaches_and_the_servos_say_so(capsys):
    arm = load_arm("so101-arm.toml")
    target = arm.fk([math.radians(v) for v in (15, 20, 10, 30, 0, 0)]).tip
    code, stdout, _ = run_cli(capsys, ["--arm", "so101-arm.toml", "move",
                                       *(repr(v) for v in target), "--json"])
    assert code == 0
    report = json.loads(stdout.splitlines()[-1])
    assert math.dist(report["achieved"], target) < 2 * arm.tolerance


def test_move_with_tip_reports_that_tips_position(capsys):
    arm = load_arm("so101-arm.toml")
    target = arm.fk([math.radians(v) for v in (15, 20, 10, 30, 0, 0)]).tips["wrist_link"]
    code, stdout, _ = run_cli(capsys, ["--arm", "so101-arm.toml", "move",
                                       *(repr(v) for v in target), "--tip", "wrist_link",
                                       "--json"])
    assert code == 0
    report = json.loads(stdout.splitlines()[-1])
    assert math.dist(report["achieved"], target) < 2 * arm.tolerance


def test_a_urdf_arm_needs_only_its_tolerance_from_the_default(tmp_path):
    arm = Arm(parse_urdf(TILTED, "t.urdf"))
    assert arm.tolerance == 0.0005 and arm.units == "m"


SIM_ARMS = [
    ("so101-arm.toml", "sim://?protocol=feetech&ids=1,2,3,4,5,6"),
    ("koch-arm.toml", "sim://?protocol=dxl2&ids=1,2,3,4,5,6&model=XL430-W250,XL430-W250,"
                      "XL330-M288,XL330-M288,XL330-M288,XL330-M288"),
]


@pytest.mark.parametrize("arm, port", SIM_ARMS, ids=["so101", "koch"])
def test_demo_runs_the_shipped_arm_on_the_byte_level_simulator(capsys, arm, port):
    code, stdout, err = run_cli(capsys, ["--port", port, "--arm", arm, "demo", "--targets", "3",
                                         "--speed", "360", "--json"])
    assert code == 0, err
    rows = [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]
    moves = [r for r in rows if r.get("type") == "row"]
    assert len(moves) == 6
    assert all(r["converged"] and r["moved"] for r in moves)
    # the servos' own positions, read back through the vendor SDK, put the tip on target
    assert all(r["achieved_error"] < 3 * 0.0005 for r in moves)


def test_a_urdf_alone_finds_its_calibration_beside_it(capsys):
    # beside so101.urdf: so101-arm.toml (an arm file pointing at it) and
    # so101-arm-sts3215.toml (the calibration); only the second is a calibration
    code, stdout, err = run_cli(capsys, ["--arm", "so101.urdf", "status", "--json"])
    assert code == 0, err
    assert "shoulder_pan" in stdout and "gripper" in stdout


def test_convert_says_the_round_trip_and_refuses_what_toml_cannot_hold(tmp_path, capsys):
    out = tmp_path / "koch.toml"
    code, stdout, _ = run_cli(capsys, ["arm", "convert", "koch.urdf", "-o", str(out), "--json"])
    report = json.loads(stdout)
    assert code == 0 and report["fk_difference"] < 1e-12 and report["fk_poses"] == 50
    clash = tmp_path / "clash.urdf"
    clash.write_text(TILTED.replace('name="tool"', 'name="j1"').replace('link="tool"',
                                                                        'link="j1"'))
    code, _, err = run_cli(capsys, ["arm", "convert", str(clash), "-o", str(tmp_path / "c.toml")])
    assert code == 2 and "link 'j1' has the name of a joint" in err
    dotted = tmp_path / "dotted.urdf"
    dotted.write_text(TILTED.replace('"tool"', '"tool.1"'))
    assert load_arm(dotted).tips[0] == "tool.1"          # fine as a URDF arm
    code, _, err = run_cli(capsys, ["arm", "convert", str(dotted)])
    assert code == 2 and "cannot be written in servokin's TOML format" in err
    assert not (tmp_path / "c.toml").exists()
