"""What servokin writes, and where it refuses to: only regular files are replaced (a device,
a FIFO, a folder never), a conversion never replaces its own source, a replaced file keeps
its permissions and a new one gets 0666 less the umask, and a symbolic link to a file of
yours is followed (the link stays)."""

from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path

import pytest

from helpers import run_cli
from servokin.errors import UsageError
from servokin import fileio
from servokin.fileio import atomic_write_text
from servokin.resources import shipped_dir

SO101_URDF = shipped_dir() / "so101.urdf"


def _mode(path: Path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def urdf(tmp_path) -> Path:
    copy = tmp_path / "X.urdf"
    shutil.copy(SO101_URDF, copy)
    return copy


def test_convert_onto_a_fifo_is_refused_even_with_force(capsys, tmp_path, urdf):
    fifo = tmp_path / "out.toml"
    os.mkfifo(fifo)
    code, _, err = run_cli(capsys, ["arm", "convert", str(urdf), "-o", str(fifo), "--force"])
    assert code == 2 and "FIFO" in err and "nothing was written" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_link_to_a_device_is_refused_and_left_alone(capsys, tmp_path, urdf):
    link = tmp_path / "null.toml"
    link.symlink_to(os.devnull)
    code, _, err = run_cli(capsys, ["arm", "convert", str(urdf), "-o", str(link), "--force"])
    assert code == 2 and "a device" in err
    assert link.is_symlink() and os.readlink(link) == os.devnull
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)


def test_convert_never_replaces_its_own_source(capsys, urdf):
    before = urdf.read_bytes()
    code, _, err = run_cli(capsys, ["arm", "convert", str(urdf), "-o", str(urdf), "--force"])
    assert code == 2 and "is the file being converted" in err
    assert urdf.read_bytes() == before


def test_convert_never_replaces_the_urdf_an_arm_file_points_at(capsys, tmp_path, urdf):
    arm = tmp_path / "mine.toml"
    arm.write_text('urdf = "X.urdf"\n', encoding="utf-8")
    before = urdf.read_bytes()
    code, _, err = run_cli(capsys, ["arm", "convert", str(arm), "-o", str(urdf), "--force"])
    assert code == 2 and "is the file being converted" in err
    assert urdf.read_bytes() == before


def test_save_plot_onto_a_fifo_is_refused_before_anything_moves(capsys, tmp_path):
    fifo = tmp_path / "plot.png"
    os.mkfifo(fifo)
    code, out, err = run_cli(capsys, ["move", "2", "5.5", "2", "--save-plot", str(fifo)])
    assert code == 2 and "FIFO" in err and out == ""
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "cal.toml"
    target.write_text("old\n", encoding="utf-8")
    os.chmod(target, 0o664)
    atomic_write_text(target, "new\n")
    assert target.read_text(encoding="utf-8") == "new\n"
    assert _mode(target) == 0o664


def test_a_new_file_gets_0666_less_the_umask(tmp_path):
    old = os.umask(0o002)
    try:
        atomic_write_text(tmp_path / "new.toml", "x\n")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "new.toml") == 0o664


def test_the_cli_keeps_a_group_readable_calibration_so(capsys, tmp_path, urdf):
    out = tmp_path / "so101-own.toml"
    out.write_text("# mine\n", encoding="utf-8")
    os.chmod(out, 0o664)
    code, _, err = run_cli(capsys, ["arm", "convert", str(urdf), "-o", str(out), "--force"])
    assert code == 0, err
    assert _mode(out) == 0o664 and out.read_text(encoding="utf-8").startswith("# so101")


def test_a_link_to_a_file_of_yours_is_followed(tmp_path):
    real = tmp_path / "real.toml"
    real.write_text("old\n", encoding="utf-8")
    link = tmp_path / "link.toml"
    link.symlink_to(real)
    written = atomic_write_text(link, "new\n")
    assert link.is_symlink() and written == real
    assert real.read_text(encoding="utf-8") == "new\n"


def test_a_dangling_link_is_refused(tmp_path):
    link = tmp_path / "link.toml"
    link.symlink_to(tmp_path / "gone.toml")
    with pytest.raises(UsageError, match="does not exist"):
        fileio.output_target(link)
    assert not (tmp_path / "gone.toml").exists()


def test_a_folder_is_refused(tmp_path):
    with pytest.raises(UsageError, match="a folder"):
        atomic_write_text(tmp_path, "x")
