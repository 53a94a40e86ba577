"""Enter presses read in the background, and the rule for replacing files."""

from __future__ import annotations

import io
import time

import pytest

from servokin.cli.lineinput import LineReader, check_output, is_shipped
from servokin.errors import UsageError
from servokin.resources import shipped_dir


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_lines_then_the_end_of_input():
    reader = LineReader(io.StringIO("one\r\n\nthree\n"))
    assert [reader.read_line(), reader.read_line(), reader.read_line()] == ["one", "", "three"]
    assert reader.read_line() is None and reader.ended


def test_polling_does_not_block_and_consumes_one_line():
    reader = LineReader(io.StringIO("\n"))
    deadline = time.monotonic() + 10      # generous: a busy machine may starve the reader thread
    while not reader.line_ready():
        assert time.monotonic() < deadline
    # The line is used up; what is left is the end of the input (also "ready").
    assert reader.read_line() is None


def test_a_new_file_is_fine_and_a_missing_folder_is_not(tmp_path):
    assert check_output(tmp_path / "new.toml", force=False, reader=None, what="x") == \
        tmp_path / "new.toml"
    with pytest.raises(UsageError, match="does not exist"):
        check_output(tmp_path / "no" / "new.toml", force=False, reader=None, what="x")
    with pytest.raises(UsageError, match="not a file"):
        check_output(tmp_path, force=True, reader=None, what="x")


@pytest.mark.parametrize("answer, allowed", [("y\n", True), ("yes\n", True), ("\n", False),
                                             ("n\n", False), ("", False)])
def test_on_a_terminal_an_existing_file_is_replaced_only_after_a_yes(tmp_path, answer, allowed):
    mine = tmp_path / "mine.toml"
    mine.write_text("x")
    err = io.StringIO()
    reader = LineReader(Terminal(answer))
    if allowed:
        assert check_output(mine, force=False, reader=reader, what="calibration",
                            err=err) == mine
    else:
        with pytest.raises(UsageError, match="not replacing"):
            check_output(mine, force=False, reader=reader, what="calibration", err=err)
    assert "Replace it with the new calibration? [y/N]" in err.getvalue()


def test_a_shipped_file_is_asked_about_even_with_force():
    shipped = shipped_dir() / "thesis-arm-xl430.toml"
    assert is_shipped(shipped)
    err = io.StringIO()
    with pytest.raises(UsageError):
        check_output(shipped, force=True, reader=LineReader(Terminal("\n")), what="x",
                     err=err)
    assert "a file servokin ships" in err.getvalue()
    with pytest.raises(UsageError, match="ships"):
        check_output(shipped, force=True, reader=None, what="x")
