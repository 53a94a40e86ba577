"""An ``e`` step moves the arm one solver iteration towards the target, not to it: once the
servos are at the step's pose, the move has arrived ("move: arrived"), while the tip's
distance to the target is shown on its own line."""

from __future__ import annotations

from .conftest import run_app, settle
from servokin.tui.session import JogSession


def test_a_step_that_arrived_says_arrived(controller):
    session = JogSession(controller, solver="jacobian")
    out = {}

    async def scenario(pilot):
        await pilot.press("t")                       # tracking off: the keys move the target
        await pilot.press("up", "up", "left")
        await pilot.press("e")
        out["text"] = await settle(pilot, session)

    run_app(session, scenario)
    snap = session.snapshot()
    assert session.last.kind == "step" and session.last.error > controller.arm.tolerance
    assert snap.bus.move == "arrived"
    assert "move: arrived" in out["text"] and "not arrived" not in out["text"]
