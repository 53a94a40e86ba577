"""A saved PNG goes through servokin's one safe writer: no temporary name another user could
guess and pre-place (a link there would have Qt write through it), and no device or FIFO at
the path replaced."""

from __future__ import annotations

import os
import stat

import pytest

pytest.importorskip("pyqtgraph")
pytest.importorskip("PySide6")

from .test_window import view  # noqa: E402,F401


def test_a_link_at_the_old_predictable_temporary_name_writes_nothing_through_it(view, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n", encoding="utf-8")
    path = tmp_path / "plot.png"
    # the name the plot used to write first: its own name and the view's id, both known
    (tmp_path / f".{path.name}.{id(view):x}.tmp").symlink_to(victim)
    view.save_png(path)
    assert victim.read_text(encoding="utf-8") == "precious\n"
    assert path.read_bytes().startswith(b"\x89PNG")


def test_a_fifo_named_png_is_not_replaced(view, tmp_path):
    fifo = tmp_path / "plot.png"
    os.mkfifo(fifo)
    with pytest.raises(Exception, match="FIFO"):
        view.save_png(fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_the_png_gets_the_mode_a_new_file_gets(view, tmp_path):
    old = os.umask(0o027)
    try:
        view.save_png(tmp_path / "plot.png")
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(tmp_path / "plot.png").st_mode) == 0o640
