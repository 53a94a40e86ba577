"""The thesis arm on the mock bus in simulated time, for the jog's session and screen.

Moves take no wall time: the controller sleeps by advancing a :class:`ManualClock` that the
simulated servos move by. The servos start at ``START_DEG`` (elbow bent), so the target can
move a step in every direction and stay in reach.
"""

from __future__ import annotations

import asyncio
import html
import re

import pytest

from helpers import make_controller, make_sim

START_DEG = (0.0, 0.0, 60.0)
SIZE = (130, 45)


@pytest.fixture
def sim(calibration, clock):
    return make_sim(calibration, clock, START_DEG)


@pytest.fixture
def controller(thesis, calibration, sim, clock):
    ctl = make_controller(thesis, calibration, sim, clock, speed_deg_s=90.0)
    yield ctl
    ctl.close()


class FakePlot:
    """Stands in for servokin.plot.LivePlot: records what the jog asks of it."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []
        self.samples: list = []
        self.closed = 0

    def observe(self, sample) -> None:
        self.samples.append(sample)

    def turn(self, d_azimuth_deg, d_elevation_deg) -> None:
        self.calls.append(("turn", d_azimuth_deg, d_elevation_deg))

    def zoom(self, factor) -> None:
        self.calls.append(("zoom", factor))

    def close(self) -> None:
        self.closed += 1


_TEXT = re.compile(r'<text class="[^"]*" x="([\d.]+)" y="[\d.]+" textLength="([\d.]+)" '
                   r'clip-path="url\(#[^)]*-line-(\d+)\)">([^<]*)</text>')


def screen_text(app) -> str:
    """The rendered screen as plain text, read back from Textual's SVG screenshot."""
    rows: dict[int, list[tuple[float, str]]] = {}
    cell = None
    for m in _TEXT.finditer(app.export_screenshot()):
        x, length, line = float(m[1]), float(m[2]), int(m[3])
        body = html.unescape(m[4]).replace("\xa0", " ")
        if body and cell is None:
            cell = length / len(body)
        rows.setdefault(line, []).append((x, body))
    lines = []
    for line in range(max(rows, default=-1) + 1):
        chars: list[str] = []
        for x, body in sorted(rows.get(line, [])):
            col = round(x / cell)
            chars.extend(" " * (col - len(chars)))
            chars[col:col + len(body)] = list(body)
        lines.append("".join(chars).rstrip())
    return "\n".join(lines)


async def settle(pilot, session) -> str:
    """Wait for the motion thread to finish, redraw, and return the screen's text."""
    assert session.mover.wait_idle(10.0), "the move did not finish"
    pilot.app.update_view()
    await pilot.pause()
    return screen_text(pilot.app)


def run_app(session, scenario, size=SIZE):
    """Run ``await scenario(pilot)`` against a JogApp on ``session`` (started, then closed)."""
    from servokin.tui.jog import JogApp

    async def main():
        app = JogApp(session)
        async with app.run_test(size=size) as pilot:
            await pilot.pause()
            await scenario(pilot)
        return app

    with session:
        return asyncio.run(main())
