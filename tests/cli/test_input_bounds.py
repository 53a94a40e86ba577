"""Inputs too big to be meant get one clear error (exit 2), not memory and time without end:
an endless file, a tip speed that never gets anywhere (or one no arm has), URDFs and arm
files with more joints than any servo bus carries."""

from __future__ import annotations

import subprocess
import sys

import pytest

from helpers import run_cli
from servokin.errors import InvalidTargetError
from servokin.kinematics import load_arm
from servokin.workflows import path as paths

# A command that would hang on these inputs is ended after this long (the test then fails).
GUARD_S = 60.0


def _servokin(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "servokin", *argv], capture_output=True,
                          text=True, timeout=GUARD_S)


def chain_urdf(joints: int) -> str:
    """A URDF chain of ``joints`` revolute joints."""
    lines = ['<robot name="long">', '<link name="l0"/>']
    for i in range(1, joints + 1):
        lines.append(f'<link name="l{i}"/><joint name="j{i}" type="revolute">'
                     f'<parent link="l{i - 1}"/><child link="l{i}"/><origin xyz="0 0 0.01"/>'
                     '<axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint>')
    return "\n".join(lines + ["</robot>"])


def test_ik_from_an_endless_file_is_refused():
    done = _servokin("ik", "--from-file", "/dev/zero")
    assert done.returncode == 2
    assert "/dev/zero: is larger than 16 MB" in done.stderr
    assert done.stderr.count("\n") == 1


@pytest.mark.parametrize("speed", ["1e-9", "1e9"])
def test_a_line_at_a_tip_speed_no_arm_has_is_refused(speed):
    done = _servokin("move", "--line", "2", "5.5", "2", "--speed-units-s", speed)
    assert done.returncode == 2, done.stderr
    assert "tip speed" in done.stderr and "unit per second" in done.stderr
    assert done.stdout == ""


def test_the_tip_speed_bounds_follow_the_reach():
    arm = load_arm("thesis-arm.toml")
    reach = paths.reach_of(arm, None)
    for bad in (1e-9, reach * 1e-4, reach * 10.1, 1e9):
        with pytest.raises(InvalidTargetError, match="tip speed"):
            paths.check_speed(bad, arm, None)
    assert paths.check_speed(reach * 1e-3, arm, None) == pytest.approx(reach * 1e-3)
    # however slow, a line is at most 20,000 waypoints and sent at 10 Hz or more
    spacing = paths.spacing_for(arm, None, reach * 1e-3, 50.0)
    assert 2 * reach / spacing <= 20_000 and reach * 1e-3 / spacing >= 10.0


@pytest.mark.parametrize("joints", [200, 500, 3000])
def test_a_urdf_with_more_joints_than_a_bus_carries_is_refused(capsys, tmp_path, joints):
    urdf = tmp_path / "long.urdf"
    urdf.write_text(chain_urdf(joints), encoding="utf-8")
    code, out, err = run_cli(capsys, ["--arm", str(urdf), "arm", "show"])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "at most" in err and "long.urdf" in err


def test_a_urdf_of_64_joints_still_loads(tmp_path):
    urdf = tmp_path / "long.urdf"
    urdf.write_text(chain_urdf(64), encoding="utf-8")
    assert len(load_arm(urdf).joint_names) == 64


def test_a_toml_arm_with_too_many_joints_is_refused(capsys, tmp_path):
    joints = "".join(f'[[joints]]\nname = "j{i}"\nparent = "{"base" if i == 0 else f"j{i - 1}"}"\n'
                     'axis = [0, 1, 0]\norigin = [0, 0, 1]\nlimits_deg = [-90, 90]\n\n'
                     for i in range(65))
    arm = tmp_path / "long.toml"
    arm.write_text(f'units = "mm"\ntolerance = 0.5\n\n{joints}[[tips]]\nname = "hand"\n'
                   'parent = "j64"\norigin = [1, 0, 0]\n', encoding="utf-8")
    code, _, err = run_cli(capsys, ["--arm", str(arm), "arm", "show"])
    assert code == 2 and "65 joints" in err and "at most 64" in err


def test_a_path_file_with_too_many_waypoints_is_refused(tmp_path, monkeypatch):
    from servokin.workflows import pathfile

    monkeypatch.setattr(pathfile, "MAX_PATH_WAYPOINTS", 5)
    file = tmp_path / "long.csv"
    file.write_text("".join(f"{i},0,0\n" for i in range(6)), encoding="utf-8")
    from servokin.errors import ConfigError

    with pytest.raises(ConfigError, match="more than 5 waypoints"):
        paths.read_path(file)
