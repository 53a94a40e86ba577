"""Bad option values are refused at parse time (exit 2) before anything moves."""

from __future__ import annotations

import pytest

from servokin.cli import main


@pytest.mark.parametrize("command", [["move", "2", "5.5", "2"], ["joints", "10", "0", "20"]])
@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf"])
def test_a_timeout_that_is_not_a_positive_number_is_refused(command, value, capsys):
    # --timeout nan never expired: a move that did not arrive waited forever.
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--timeout", value])
    assert exit_.value.code == 2
    assert "timeout must be a positive number" in capsys.readouterr().err
