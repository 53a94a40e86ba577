"""The jog with the real live plot (``--plot``), drawn offscreen in its own process."""

from __future__ import annotations

import pytest

from servokin.tui.session import JogSession

from .conftest import run_app, settle

pytest.importorskip("pyqtgraph")
pytest.importorskip("PySide6")


def test_the_jog_feeds_turns_zooms_and_closes_the_real_plot(controller, monkeypatch):
    from servokin.plot import LivePlot

    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")
    plot = LivePlot.start(arm_file=str(controller.arm.path),
                          joint_names=list(controller.calibration.joint_names),
                          title="servokin jog", show=False)
    session = JogSession(controller, plot=plot)
    out = {}

    async def scenario(pilot):
        await pilot.press("up", "left")
        await settle(pilot, session)
        await pilot.press("a", "w", "z", "u", "d", "s")
        out["text"] = await settle(pilot, session)
        out["alive"] = plot.alive

    app = run_app(session, scenario)
    assert app.failure is None and out["alive"]
    assert "plot: open" in out["text"]
    assert "plot view turned +0° azimuth, -15° elevation" in out["text"]   # s, the last key
    assert plot.sent > 0 and plot.dropped == 0           # the moves reached the plot
    assert plot.closed and not plot.alive                 # and the jog closed it
