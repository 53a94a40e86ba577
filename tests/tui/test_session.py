"""The jog's logic and motion thread, without a screen."""

from __future__ import annotations

import math
import threading

import pytest

from servokin.errors import KinematicsError, UsageError
from servokin.tui.mover import Mover
from servokin.tui.session import THESIS_AXES, Axes, JogSession, default_step, step_ladder
from servokin.tui.sketch import side_and_top

from helpers import make_controller, make_sim

from .conftest import START_DEG


def test_thesis_axes_are_the_documented_directions():
    assert THESIS_AXES.unit("up") == (0.0, 1.0, 0.0)
    assert THESIS_AXES.unit("down") == (0.0, -1.0, 0.0)
    assert THESIS_AXES.unit("left") == (1.0, 0.0, 0.0)    # the arm's left: +x
    assert THESIS_AXES.unit("right") == (-1.0, 0.0, 0.0)
    assert THESIS_AXES.unit("forward") == (0.0, 0.0, 1.0)
    assert THESIS_AXES.unit("back") == (0.0, 0.0, -1.0)
    assert str(THESIS_AXES) == "+y,+x,+z"


def test_axes_parse_for_another_frame_and_refuse_nonsense():
    so100 = Axes.parse("+z,+y,+x")
    assert so100.unit("up") == (0.0, 0.0, 1.0) and so100.unit("forward") == (1.0, 0.0, 0.0)
    assert Axes.parse("y,-x,z").unit("left") == (-1.0, 0.0, 0.0)
    for bad in ("+y,+y,+z", "+y,+x", "up,left,forward", "+y,+x,+z,+x", ""):
        with pytest.raises(UsageError, match="three different axes"):
            Axes.parse(bad)
    with pytest.raises(UsageError, match="unknown direction"):
        THESIS_AXES.unit("sideways")


def test_default_step_is_about_a_thirtieth_of_the_reach_on_the_ladder():
    assert default_step(3.0) == pytest.approx(0.1)        # the thesis arm
    assert default_step(400.0) == pytest.approx(10.0)     # a desktop arm in mm
    ladder = step_ladder()
    assert ladder == sorted(ladder)
    assert all(ladder[i + 1] / ladder[i] <= 2.5 + 1e-9 for i in range(len(ladder) - 1))


def test_step_changes_walk_the_ladder_and_stop_at_its_ends(controller):
    session = JogSession(controller, step=0.1)
    session.change_step(+1)
    assert session.step == pytest.approx(0.2)
    session.change_step(+1)
    assert session.step == pytest.approx(0.5)
    session.change_step(-1)
    session.change_step(-1)
    session.change_step(-1)
    assert session.step == pytest.approx(0.05)
    odd = JogSession(controller, step=0.3)                # off the ladder: to the next rung
    odd.change_step(+1)
    assert odd.step == pytest.approx(0.5)
    tiny = JogSession(controller, step=1e-4)
    tiny.change_step(-1)
    assert tiny.step == pytest.approx(1e-4)
    for bad in (0, -1, float("nan"), "x"):
        with pytest.raises(UsageError, match="--step"):
            JogSession(controller, step=bad)


def test_a_full_solve_that_does_not_converge_moves_nothing(controller, monkeypatch):
    """A named method that gives up (here: forced by a budget of 2 iterations, as if it had
    stalled) leaves the arm where it is and says so; e steps on from there."""
    import servokin.kinematics as kin

    real = kin.solve

    def stingy(arm, target, **kw):
        if kw.get("max_iter") is None:
            kw["max_iter"] = 2
        return real(arm, target, **kw)

    monkeypatch.setattr(kin, "solve", stingy)
    with JogSession(controller, solver="jacobian") as session:
        session.toggle_track()
        for _ in range(4):
            session.nudge("up")
        session.toggle_track()
        session.nudge("up")
        assert session.last.reachable and not session.last.converged
        assert session.last.angles_deg is None and "did not move" in session.message
        assert session.mover.wait_idle() and session.snapshot().bus.moves == 0


def test_e_steps_from_the_commanded_pose_not_from_where_the_servos_are_yet(controller):
    """Three quick presses are three iterations, whatever the servos have reached."""
    from servokin.kinematics import solve

    with JogSession(controller, solver="ccd") as session:
        session.toggle_track()
        for _ in range(3):
            session.nudge("up")
        q = [math.radians(a) for a in session.current_pose_deg()]
        expected = []
        for _ in range(3):
            r = solve(controller.arm, session.target, solver="ccd", start_rad=q, max_iter=1)
            q = list(r.angles_rad)
            expected.append(r.error)
        got = []
        for _ in range(3):
            session.single_step()
            got.append(session.last.error)
        assert got == pytest.approx(expected, rel=1e-6, abs=1e-9)


def test_a_new_request_supersedes_the_move_in_progress(thesis, calibration, clock):
    """The first move is cut off at its next control period; the arm then goes to the
    second goal from wherever the first had got, without a jump."""
    sim = make_sim(calibration, clock, start_deg=(0.0, 0.0, 60.0))
    started, proceed = threading.Event(), threading.Event()
    calls = {"n": 0}

    def slow_sleep(seconds):
        calls["n"] += 1
        clock.advance(seconds)
        if calls["n"] == 5:           # a few goals into the first move
            started.set()
            proceed.wait(5.0)

    ctl = make_controller(thesis, calibration, sim, clock, speed_deg_s=30.0)
    ctl.sleep = slow_sleep
    goals = []
    ctl.observers.append(lambda s: goals.append(s.goal_deg) if s.present_deg is None else None)
    mover = Mover(ctl).start()
    try:
        mover.request((0.0, 0.0, 120.0))          # 60° at 30°/s: 2 s, 100 periods
        assert started.wait(5.0)
        mover.request((0.0, 0.0, 50.0))
        proceed.set()
        assert mover.wait_idle(10.0)
        view = mover.view
        assert view.move == "arrived" and view.moves == 1   # only the second one finished
        assert view.superseded == 1
        assert view.present_deg[2] == pytest.approx(50.0, abs=0.3)
        elbow = [g[2] for g in goals]
        # The new request came in during the 5th pause, after the 5th goal (60 + 5 x 0.6°):
        # the first move sent nothing more; the 6th goal already heads for 50°.
        per_period = 30.0 / ctl.rate_hz
        assert max(elbow) == elbow[4] == pytest.approx(60.0 + 5 * per_period, abs=0.1)
        assert elbow[5] < elbow[4]
        steps = [abs(b - a) for a, b in zip(elbow, elbow[1:])]
        assert max(steps) <= 30.0 / ctl.rate_hz + 1e-6   # never faster than the speed limit
    finally:
        mover.stop()
        ctl.close()
    assert ctl.sleep is slow_sleep                 # the controller's sleep is given back


def _wait_for(condition, seconds=5.0):
    done = threading.Event()
    for _ in range(int(seconds / 0.01)):
        if condition():
            return True
        done.wait(0.01)
    return condition()


def test_mover_polls_pose_torque_and_faults_between_moves(thesis, calibration, clock):
    from servokin.tui.render import render_status

    sim = make_sim(calibration, clock, START_DEG)
    ctl = make_controller(thesis, calibration, sim, clock)
    mover = Mover(ctl, poll_s=0.01, health_s=0.01).start()
    try:
        assert _wait_for(lambda: mover.view.torque_by_id is not None)
        assert mover.view.torque_words == "torque off" and not mover.view.fault_words
        servo = sim.servos[0]
        before = mover.view.present_ticks[servo.id]
        servo.set_position(before + 100)                  # moved by hand, torque off
        assert _wait_for(lambda: mover.view.present_ticks[servo.id] == before + 100)
        mover.request((0.0, 0.0, 30.0))
        assert mover.wait_idle()
        assert _wait_for(lambda: mover.view.torque_by_id is not None)
        assert mover.view.torque_words == "torque on" and mover.view.holding
        sim.servos[1].inject_fault("overload")            # the servo cuts its torque
        assert _wait_for(lambda: mover.view.fault_words)
        view = mover.view
        assert "servo 2" in view.fault_words and "overload" in view.fault_words.lower()
        assert view.torque_words == "torque OFF at servo 2" and not view.holding
        with JogSession(ctl, mover=mover) as session:
            text = render_status(session.snapshot()).plain
            assert "torque OFF at servo 2" in text and "errors: servo 2" in text
            # the arm may give way now: the next solve starts from the pose read back
            assert session.current_pose_deg() == mover.view.present_deg
    finally:
        mover.stop()
        ctl.close()


def test_close_stops_the_thread_closes_plot_and_controller_once(controller):
    class Plot:
        closed = 0

        def observe(self, sample):
            pass

        def close(self):
            Plot.closed += 1
            raise RuntimeError("the plot process is gone")

    session = JogSession(controller, plot=Plot()).start()
    session.nudge("up")
    state = session.close()
    assert state == "holding its position" and session.close() == state
    assert Plot.closed == 1 and not controller.bus.is_open
    assert not session.mover._thread.is_alive()


def test_sketch_draws_the_pose_where_it_is(thesis):
    """Side view: at rest the arm lies on the shoulder's row; with the shoulder raised 90°
    (up/down joint about x) the hand is straight above or below it."""
    def views(angles_deg):
        fk = thesis.fk([math.radians(a) for a in angles_deg])
        return side_and_top(thesis, fk.joints, fk.tips, fk.tip, THESIS_AXES)

    side, top = views((0, 0, 0))
    middle = len(side) // 2
    assert "@" in side[middle] and "o" in side[middle]
    assert side[middle].index("o") < side[middle].index("@")      # forward is to the right
    side_up, _ = views((-90, 0, 0))
    rows = [i for i, line in enumerate(side_up) if "@" in line]
    assert rows and rows[0] != middle
    fk = thesis.fk([math.radians(-90), 0, 0])
    assert (rows[0] < middle) == (fk.tip[1] > 6.4)                  # up is up
    _, top_left = views((0, 90, 0))                                 # beta +90°: towards +x
    rows = [i for i, line in enumerate(top_left) if "@" in line]
    assert rows and rows[0] < middle                                 # left is up in the top view


def test_the_jog_holds_from_its_start_so_quitting_at_once_leaves_it_holding(controller, sim):
    assert all(s.read("Torque_Enable") == 0 for s in sim.servos)   # limp before the jog
    ticks = {s.id: s.read("Present_Position") for s in sim.servos}
    session = JogSession(controller).start()
    assert session.snapshot().bus.torque_on                          # shown at once
    for servo in sim.servos:                                          # held where it was
        assert servo.read("Torque_Enable") == 1
        assert servo.read("Goal_Position") == ticks[servo.id]
    assert session.close() == "holding its position" and not controller.bus.is_open


def test_a_joint_outside_its_range_refuses_torque_and_the_jog_does_not_start(controller, sim):
    from servokin.errors import SafetyError

    elbow = controller.calibration.joints[2]
    sim.servos[2].set_position(elbow.min_tick - 200)                 # bent back by hand
    session = JogSession(controller)
    with pytest.raises(SafetyError, match="outside its calibrated range"):
        with session:
            pass
    assert not controller.bus.is_open and session.left_state is not None
    assert all(s.read("Torque_Enable") == 0 for s in sim.servos)


def test_a_stretched_out_arm_is_told_which_key_makes_room(thesis, calibration, clock,
                                                          controller):
    straight = make_controller(thesis, calibration, make_sim(calibration, clock, (0, 0, 0)),
                               clock)
    try:
        assert "press Page Down (back) first" in JogSession(straight).message
    finally:
        straight.close()
    assert JogSession(controller).message.startswith("ready: arrows")   # elbow bent: room


def test_a_jacobian_step_from_the_straight_arm_says_it_is_stuck_and_ccd_is_not(
        thesis, calibration, clock):
    """The study's lesson: at rest the thesis arm is straight, a singular pose for the
    Jacobian, which cannot pull the hand back along the arm (nor can one CCD sweep, the
    target being on the line of the joints); a full solve gets out, by its restarts."""
    straight = make_controller(thesis, calibration, make_sim(calibration, clock, (0, 0, 0)),
                               clock)
    with JogSession(straight, solver="jacobian", track=False) as session:
        session.nudge("back")
        session.nudge("back")
        session.single_step()
        assert session.last.error == pytest.approx(0.2, abs=1e-6)
        assert "no progress: a singular pose for the Jacobian method" in session.message
        session.toggle_solver()
        session.single_step()
        assert session.message.endswith("— no progress from this pose")
        session.toggle_track()
        session.nudge("up")
        assert session.last.converged and "no progress" not in session.message
        assert session.mover.wait_idle() and session.snapshot().bus.move == "arrived"


def test_after_a_failed_move_the_next_solve_starts_from_where_the_arm_is(controller,
                                                                          monkeypatch):
    from servokin.errors import CommunicationError

    with JogSession(controller) as session:
        session.nudge("up")
        assert session.mover.wait_idle()
        real = controller.move_joints

        def fails_once(*args, **kwargs):
            monkeypatch.setattr(controller, "move_joints", real)
            raise CommunicationError(servo_id=2, port="mock://", instruction="sync write",
                                     cause="no reply")

        monkeypatch.setattr(controller, "move_joints", fails_once)
        session.nudge("up")
        assert session.mover.wait_idle()
        view = session.snapshot().bus
        assert view.move == "failed" and view.errors == 1 and "no reply" in view.last_error
        assert session.current_pose_deg() == view.present_deg != session.commanded_deg
        session.nudge("down")                      # the jog goes on
        assert session.mover.wait_idle() and session.snapshot().bus.move == "arrived"


def test_quitting_in_the_middle_of_a_move_stops_it_at_once_and_holds_there(thesis,
                                                                           calibration):
    """Real time (the controller's own sleep): a 60° move at 20 °/s takes 3 s; closing the
    session once the goal is 3° on its way (~0.15 s in) ends the thread at once and leaves the
    arm holding where it got to, not at the goal."""
    import time

    from servokin.controller import ArmController
    from servokin.sim.mockbus import MockBus

    sim = make_sim(calibration, time.monotonic, start_deg=(0.0, 0.0, 60.0))
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(thesis, calibration, bus, speed_deg_s=20.0)
    ctl.connect()
    session = JogSession(ctl).start()
    session.mover.request((0.0, 0.0, 120.0))
    # on its way: a condition, not a fixed pause (on a busy machine 0.3 s of sleep could
    # become a second, and the arm would be further than the bounds below allow)
    deadline = time.monotonic() + 10.0
    while (session.mover.view.goal_deg or (0.0, 0.0, 0.0))[2] < 63.0:
        assert time.monotonic() < deadline, "the move did not start"
        time.sleep(0.005)
    t0 = time.monotonic()
    state = session.close()
    # at once: finishing the move would take another 2.5 s and more; 1 s leaves a busy
    # machine room for the thread switches and the hold's reads
    assert time.monotonic() - t0 < 1.0
    assert state == "holding its position" and not bus.is_open
    assert session.mover.view.move == "stopped" and session.mover.view.superseded == 0
    elbow = sim.servos[2]
    assert elbow.read("Torque_Enable") == 1
    held_deg = calibration.joints[2].ticks_to_angle(elbow.read("Goal_Position"))
    assert 62.0 < held_deg < 80.0                     # short of 120°: stopped on the way


def test_key_repeat_never_drives_a_joint_faster_than_the_speed_limit(thesis, calibration):
    """Real time: requests every 7 ms (faster than the 50 Hz control period, like a held
    arrow key) must not add goal updates between the periods: from the first goal on, the goal
    moves at most speed x time (plus the one step a goal update takes). Measured from the
    first goal, not between any two: after a scheduling hiccup the controller catches up on
    its own schedule, which is its way of keeping the average speed."""
    import time

    from servokin.controller import ArmController
    from servokin.sim.mockbus import MockBus

    sim = make_sim(calibration, time.monotonic, start_deg=(0.0, 0.0, 30.0))
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    speed = 30.0
    ctl = ArmController(thesis, calibration, bus, speed_deg_s=speed)
    ctl.connect()
    samples = []
    ctl.observers.append(lambda s: samples.append((s.time_s, s.goal_deg[2])))
    mover = Mover(ctl).start()
    try:
        # at least 0.6 s and 60 requests: a busy machine stretches the 7 ms pauses, so a
        # count of requests by a deadline alone would depend on the load
        deadline = time.monotonic() + 0.6
        k = 0
        while time.monotonic() < deadline or k < 60:
            k += 1
            mover.request((0.0, 0.0, 120.0 + k * 0.01))   # always a new goal, far ahead
            time.sleep(0.007)
    finally:
        mover.stop()
        ctl.close()
    max_step = speed / ctl.rate_hz
    # the case under test happened: requests came in while moves ran and superseded them
    assert len(samples) > 10 and mover.view.superseded > 10, (len(samples), mover.view)
    t0, g0 = samples[0]
    worst = max(abs(g1 - g0) - speed * (t1 - t0) for t1, g1 in samples[1:])
    assert worst <= max_step + 1e-6, f"the goal ran {worst:.2f}° ahead of the speed limit"


def test_a_request_during_the_health_reads_ends_them_and_moves_at_once(thesis, calibration,
                                                                       clock, monkeypatch):
    """The health round is 2 reads per servo (~0.1 s behind a 16 ms USB latency): a key that
    comes in meanwhile must not wait for the rest of it."""
    sim = make_sim(calibration, clock, START_DEG)
    ctl = make_controller(thesis, calibration, sim, clock)
    events = []
    mover = Mover(ctl, poll_s=0.01, health_s=0.0)
    real_health, real_read = ctl.bus.hardware_error, ctl.bus.read

    def health(servo_id):
        events.append("health")
        if "request" not in events:       # a key press arrives during the first health read
            events.append("request")
            mover.request((0.0, 0.0, 61.0))
        return real_health(servo_id)

    def read(servo_id, name):
        if name == "Torque_Enable":
            events.append("torque")
        return real_read(servo_id, name)

    monkeypatch.setattr(ctl.bus, "hardware_error", health)
    monkeypatch.setattr(ctl.bus, "read", read)
    ctl.observers.append(lambda s: events.append("goal"))   # drive samples come first
    mover.start()
    try:
        assert _wait_for(lambda: "goal" in events)
        assert mover.wait_idle()
    finally:
        mover.stop()
        ctl.close()
    first = events.index("request")
    assert events[first + 1] == "goal", events[:first + 4]   # no more health reads first


def test_the_jog_moves_the_named_tip_of_a_urdf_arm(clock):
    from servokin.calibration import load_calibration
    from servokin.kinematics import load_arm
    from servokin.resources import resolve

    arm = load_arm("so101-arm.toml")
    calibration = load_calibration(resolve("so101-arm-sts3215.toml")).bind(arm)
    start = (0.0, 20.0, 30.0, 10.0, 0.0, 0.0)
    ctl = make_controller(arm, calibration, make_sim(calibration, clock, start), clock,
                          speed_deg_s=90.0)
    try:
        with JogSession(ctl, solver="ccd", axes=Axes.parse("+z,+y,+x"), step=0.01,
                        tip="wrist_link") as session:
            present = arm.fk([math.radians(a) for a in session.current_pose_deg()])
            assert session.target == pytest.approx(present.tips["wrist_link"])
            before = session.target
            session.nudge("up")
            assert session.mover.wait_idle()
            assert session.last.converged
            after = arm.fk([math.radians(a) for a in ctl.present_deg()]).tips["wrist_link"]
            assert after[2] - before[2] == pytest.approx(0.01, abs=0.002)
            assert session.snapshot().tip == pytest.approx(after)
        with pytest.raises(KinematicsError, match="no end effector .nowhere."):
            JogSession(ctl, tip="nowhere")
    finally:
        ctl.close()
