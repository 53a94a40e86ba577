"""The jog on ``sim://``: the byte-level simulated bus behind the real vendor SDKs, opened the
way ``servokin jog --port sim://...`` opens it, in real time."""

from __future__ import annotations

import argparse
import math
import uuid

import pytest

from servokin.cli.session import open_controller
from servokin.sim import BUSES
from servokin.tui.session import JogSession

from .conftest import run_app, settle

CASES = [("dxl2", "calibration/thesis-arm-xl430.toml"),
         ("feetech", "calibration/thesis-arm-sts3215.toml")]


@pytest.mark.parametrize("protocol,calibration", CASES, ids=[p for p, _ in CASES])
def test_keys_move_the_simulated_servos_and_quit_leaves_them_holding(protocol, calibration):
    name = f"jog{uuid.uuid4().hex[:8]}"
    args = argparse.Namespace(port=f"sim://{name}?protocol={protocol}",
                              arm="calibration/thesis-arm.toml", calibration=calibration)
    controller = open_controller(args, speed_deg_s=120.0)
    sim = BUSES.get(name)
    try:
        session = JogSession(controller)
        start = session.target
        out = {}

        async def scenario(pilot):
            out["first"] = await settle(pilot, session)
            await pilot.press("up", "left")
            out["moved"] = await settle(pilot, session)
            await pilot.press("q")

        app = run_app(session, scenario)
        assert app.return_code == 0 and app.failure is None
        assert f"sim://{name}?protocol={protocol}" in out["first"] and "torque on" in out["first"]
        # up (+y) and left (+x) by one step each, and the tip followed
        assert session.target == pytest.approx((start[0] + 0.1, start[1] + 0.1, start[2]))
        snap = session.snapshot()
        assert snap.bus.move == "arrived" and snap.bus.errors == 0
        assert math.dist(snap.tip, snap.target) < 0.02
        assert "arrived" in out["moved"] and "errors: none" in out["moved"]
        # the servos behind the SDK are where the screen says, torque on, holding
        present = {s.id: s.read("Present_Position") for s in sim.servos}
        assert all(abs(present[i] - t) <= 3 for i, t in snap.bus.present_ticks.items())
        assert all(s.read("Torque_Enable") == 1 for s in sim.servos)
        assert session.left_state == "holding its position" and not controller.bus.is_open
    finally:
        controller.close()
        BUSES.remove(name)
