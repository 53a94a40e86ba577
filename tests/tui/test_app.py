"""The jog screen, driven key by key through Textual's headless pilot."""

from __future__ import annotations

import math

import pytest

from servokin.tui.session import JogSession

from helpers import make_controller, make_sim

from .conftest import FakePlot, run_app, screen_text, settle

# The documented directions for the thesis arm: (key, axis index, sign).
KEYS = [("up", 1, 1), ("down", 1, -1), ("left", 0, 1), ("right", 0, -1),
        ("pageup", 2, 1), ("pagedown", 2, -1)]


def _ticks(sim):
    return {s.id: s.read("Present_Position") for s in sim.servos}


def test_screen_shows_every_required_field(controller):
    session = JogSession(controller)
    seen = {}

    async def scenario(pilot):
        await pilot.press("up")
        seen["text"] = await settle(pilot, session)

    run_app(session, scenario)
    text = seen["text"]
    snap = session.snapshot()
    for label in ("target", "tip", "joints", "ticks", "solver", "step", "bus"):
        assert any(line.strip().startswith(label) for line in text.splitlines()), label
    x, y, z = snap.target
    assert f"x {x:7.3f}  y {y:7.3f}  z {z:7.3f}" in text
    tx, ty, tz = snap.tip
    assert f"x {tx:7.3f}  y {ty:7.3f}  z {tz:7.3f}" in text
    for name, angle in zip(snap.joint_names, snap.bus.present_deg):
        assert f"{name} {angle:8.2f}°" in text
    for servo_id, tick in snap.bus.present_ticks.items():
        assert f"id {servo_id}: {tick:>5}" in text
    last = snap.last
    assert "CCD" in text and f"{last.iterations} iteration" in text
    assert f"error {last.error:.4g}" in text
    assert "step     0.1 unit" in text
    assert "mock://" in text and "connected" in text and "torque on" in text
    assert "errors: none" in text
    assert "q/Esc quit" in text and "+/- step size" in text  # the help line


@pytest.mark.parametrize("key,axis,sign", KEYS, ids=[k for k, _, _ in KEYS])
def test_target_keys_move_the_target_by_one_step_and_the_arm_follows(controller, sim, key,
                                                                      axis, sign):
    session = JogSession(controller)
    before = session.target
    ticks_before = _ticks(sim)
    out = {}

    async def scenario(pilot):
        await pilot.press(key)
        out["text"] = await settle(pilot, session)

    run_app(session, scenario)
    expected = list(before)
    expected[axis] += sign * 0.1
    assert session.target == pytest.approx(tuple(expected), abs=1e-12)
    snap = session.snapshot()
    assert session.last.converged and session.last.kind == "solve"
    assert _ticks(sim) != ticks_before                      # the servos moved ...
    assert snap.bus.move == "arrived"
    # ... to the target, within the solver's tolerance plus a tick's quantisation
    assert math.dist(snap.tip, snap.target) < 0.02
    assert "arrived" in out["text"]


def test_2_switches_the_solver_and_the_next_solve_uses_it(controller):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        await pilot.press("2")
        out["after_one"] = screen_text(pilot.app)
        await pilot.press("up")
        out["text"] = await settle(pilot, session)
        out["solver_used"] = session.last.solver
        await pilot.press("2")
        out["after_two"] = screen_text(pilot.app)

    run_app(session, scenario)
    assert "solver   Jacobian" in out["after_one"]
    assert out["solver_used"] == "jacobian"
    assert "last solve (Jacobian): converged" in out["text"]
    assert "solver   CCD" in out["after_two"] and session.solver == "ccd"


@pytest.mark.parametrize("solver", ["ccd", "jacobian"])
def test_e_runs_one_step_that_reduces_the_error_and_moves_there(controller, sim, solver):
    session = JogSession(controller, solver=solver)
    out = {"errors": []}

    async def scenario(pilot):
        await pilot.press("t")                   # tracking off: target keys do not solve
        await pilot.press("up", "up", "left")
        out["ticks_after_target_keys"] = _ticks(sim)
        tip = session.snapshot().tip
        out["start_error"] = math.dist(tip, session.target)
        for _ in range(3):
            await pilot.press("e")
            out["errors"].append(session.last.error)
            assert session.last.kind == "step" and session.last.iterations == 1
        out["text"] = await settle(pilot, session)

    ticks0 = _ticks(sim)
    run_app(session, scenario)
    assert out["ticks_after_target_keys"] == ticks0       # tracking off: nothing moved
    errors = out["errors"]
    assert errors[0] < out["start_error"]
    assert errors[2] < errors[1] < errors[0]
    assert "last step" in out["text"] and "1 iteration" in out["text"]
    # the arm went to the third step's pose
    snap = session.snapshot()
    assert snap.bus.present_deg == pytest.approx(session.commanded_deg, abs=0.3)
    assert _ticks(sim) != ticks0


def test_1_shows_and_hides_the_forward_kinematics_pose(controller):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        out["before"] = screen_text(pilot.app)
        await pilot.press("1")
        out["shown"] = await settle(pilot, session)
        await pilot.press("1")
        out["hidden"] = await settle(pilot, session)

    run_app(session, scenario)
    assert "forward kinematics of the present joint angles" not in out["before"]
    shown = out["shown"]
    assert "forward kinematics of the present joint angles" in shown
    fk = session.snapshot()
    for name, point in list(fk.fk_joints.items()) + list(fk.fk_tips.items()):
        assert f"{name}" in shown and f"z {point[2]:7.3f}" in shown
    assert "side: forward" in shown and "@" in shown
    assert "forward kinematics of the present joint angles" not in out["hidden"]


def test_step_size_keys_change_the_step_and_the_next_move_uses_it(controller):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        await pilot.press("plus")
        out["bigger"] = screen_text(pilot.app)
        before = session.target
        await pilot.press("down")
        await settle(pilot, session)
        out["moved"] = before[1] - session.target[1]
        await pilot.press("minus", "minus", "left_square_bracket")
        out["smaller"] = screen_text(pilot.app)
        await pilot.press("equals_sign", "right_square_bracket")   # = and ] as + does
        out["again"] = screen_text(pilot.app)

    run_app(session, scenario)
    assert "step     0.2 unit" in out["bigger"]
    assert out["moved"] == pytest.approx(0.2)
    assert "step     0.02 unit" in out["smaller"]
    assert "step     0.1 unit" in out["again"]


def test_unreachable_target_is_shown_with_the_nearest_point_and_nothing_moves(
        thesis, calibration, clock):
    sim = make_sim(calibration, clock, start_deg=(0.0, 0.0, 0.0))  # arm straight out
    ctl = make_controller(thesis, calibration, sim, clock)
    session = JogSession(ctl)
    ticks0 = _ticks(sim)
    out = {}

    async def scenario(pilot):
        await pilot.press("pageup")            # forward from full stretch: out of reach
        out["text"] = await settle(pilot, session)

    app = run_app(session, scenario)
    text = out["text"]
    assert app.failure is None
    assert "OUT OF REACH" in text and "nearest reachable point" in text
    assert "the arm did not move" in text
    nearest = session.last.nearest
    assert f"z {nearest[2]:7.3f}" in text
    assert _ticks(sim) == ticks0 and session.snapshot().bus.moves == 0
    assert session.target == pytest.approx((1.2, 6.4, 3.1))


@pytest.mark.parametrize("key,code", [("escape", 0), ("q", 0), ("ctrl+c", 130)])
def test_quit_keys_close_the_controller_and_leave_the_arm_holding(controller, sim, key, code):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        await pilot.press("up")
        await settle(pilot, session)
        await pilot.press(key)
        out["running_after_key"] = pilot.app.is_running

    app = run_app(session, scenario)
    assert app.return_code == code
    assert session.left_state == "holding its position"
    assert not controller.bus.is_open
    for servo in sim.servos:  # holding: torque on, goal = where it is
        assert servo.read("Torque_Enable") == 1
        assert abs(servo.read("Goal_Position") - servo.read("Present_Position")) <= 3


def test_torque_off_on_exit_leaves_the_arm_limp(thesis, calibration, sim, clock):
    ctl = make_controller(thesis, calibration, sim, clock, torque_off_on_exit=True)
    session = JogSession(ctl)

    async def scenario(pilot):
        await pilot.press("up")
        await settle(pilot, session)
        await pilot.press("q")

    run_app(session, scenario)
    assert session.left_state == "torque off" and not ctl.bus.is_open
    assert all(s.read("Torque_Enable") == 0 for s in sim.servos)


def test_plot_keys_turn_and_zoom_the_plot_and_moves_feed_it(controller):
    plot = FakePlot()
    session = JogSession(controller, plot=plot)
    out = {}

    async def scenario(pilot):
        await pilot.press("a", "d", "w", "s", "z", "u")
        await pilot.press("up")
        out["text"] = await settle(pilot, session)

    run_app(session, scenario)
    assert plot.calls == [("turn", -15.0, 0), ("turn", 15.0, 0), ("turn", 0, 15.0),
                          ("turn", 0, -15.0), ("zoom", 1.25), ("zoom", 0.8)]
    assert plot.samples and plot.samples[-1].target == pytest.approx(session.target)
    assert plot.closed == 1
    assert "plot: open" in out["text"]


def test_plot_keys_without_a_plot_say_so(controller):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        await pilot.press("w")
        out["text"] = await settle(pilot, session)

    app = run_app(session, scenario)
    assert app.failure is None and "no plot open" in out["text"]


def test_a_bug_in_an_action_ends_the_app_and_still_closes_the_controller(controller,
                                                                          monkeypatch):
    session = JogSession(controller)

    def broken(direction):
        raise RuntimeError("boom")

    monkeypatch.setattr(session, "nudge", broken)

    async def scenario(pilot):
        await pilot.press("up")
        await pilot.pause()

    app = run_app(session, scenario)
    assert isinstance(app.failure, RuntimeError) and app.return_code == 3
    assert session.left_state == "holding its position" or session.left_state == "torque off"
    assert not controller.bus.is_open


def test_a_vanished_port_is_shown_not_a_crash(controller, sim):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        sim.unplugged = True
        await pilot.press("up")
        out["text"] = await settle(pilot, session)

    app = run_app(session, scenario)
    assert app.failure is None
    assert "DISCONNECTED" in out["text"] and "bus error" in out["text"]
    # what is not known is not shown as known: no "torque on", no "moving" beside it
    assert "torque unknown" in out["text"] and "torque on" not in out["text"]
    assert "move: unknown (port lost)" in out["text"] and "move: moving" not in out["text"]
    assert session.left_state.startswith("unknown") or session.left_state == "closed"
    assert not controller.bus.is_open


def test_on_an_80x24_terminal_the_message_stays_and_the_views_give_way(controller):
    session = JogSession(controller)
    out = {}

    async def scenario(pilot):
        await pilot.press("1", "up")
        await settle(pilot, session)
        pilot.app.update_view()          # sized by the laid-out widgets
        await pilot.pause()
        out["text"] = screen_text(pilot.app)

    run_app(session, scenario, size=(80, 24))
    text = out["text"]
    assert "moving to the target" in text and "q/Esc" in text        # message and help
    assert "forward kinematics of the present joint angles" in text
    assert "a taller terminal shows the side and top views" in text and "side:" not in text
