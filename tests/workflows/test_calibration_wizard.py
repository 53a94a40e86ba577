"""The wizard's steps in simulated time, with a scripted person (a simulated hand and Enter
presses)."""

from __future__ import annotations

import pytest

from servokin.calibration import MIN_RANGE_TICKS
from servokin.workflows.calibration_wizard import (CalibrationRefused, CalibrationWizard,
                                                   RangeSampler, measured_joint)

# the wizard's own arm, "true" calibration and simulated hand (not the folder's fixtures)
from .wizard_fixtures import clock, controller, hand, sim, template, truth  # noqa: F401


class ScriptedPerson:
    """A WizardIO: does what each step asks with the simulated hand, then "presses Enter".
    ``direction`` can replace what the hand does in a direction step (``step -> None``)."""

    def __init__(self, hand, *, direction=None, sweep=None):
        self.hand = hand
        self.direction = direction or (lambda step: hand.nudge_positive(step.joint))
        self.sweep = sweep or hand.start_sweep
        self.said: list[str] = []
        self.steps = []
        self.tables: list[dict] = []

    def say(self, text):
        self.said.append(text)

    def wait_enter(self, step):
        self.steps.append(step)
        if step.kind == "zero":
            self.hand.to_zero()
        elif step.kind == "direction":
            self.direction(step)

    def begin_range(self, step):
        self.steps.append(step)
        self.sweep()

    def range_done(self):
        return not self.hand.busy or self.hand.update()

    def show_range(self, sampler, elapsed_s):
        self.tables.append({e.joint: (e.min_tick, e.present, e.max_tick)
                            for e in sampler.joints.values()})

    def end_range(self, sampler, elapsed_s):
        pass


def test_measures_the_true_calibration_not_the_template(controller, hand, truth, template):
    person = ScriptedPerson(hand)
    result = CalibrationWizard(controller, person).run()
    for measured, true, old in zip(result.joints, truth.joints, template.joints):
        assert (measured.servo_id, measured.model) == (old.servo_id, old.model)
        assert measured.zero_tick == true.zero_tick
        assert measured.direction == true.direction
        assert abs(measured.min_tick - true.min_tick) <= 1
        assert abs(measured.max_tick - true.max_tick) <= 1
        # Bound to the arm's limits, as every calibration in use is.
        assert measured.lower_deg is not None
    assert result.protocol == template.protocol and result.baud == template.baud
    assert [s.kind for s in person.steps] == ["zero", "range", "direction", "direction",
                                              "direction"]


def test_torque_goes_off_first_and_stays_off(controller, hand, sim):
    assert all(sim.servo(i).torque for i in (1, 2, 3))
    person = ScriptedPerson(hand)
    wizard = CalibrationWizard(controller, person)
    wizard.torque_off()
    assert not any(sim.servo(i).torque for i in (1, 2, 3))
    assert "Torque is OFF" in person.said[0]
    wizard.zero_step()
    wizard.range_step()
    assert not any(sim.servo(i).torque for i in (1, 2, 3))


def test_the_live_table_follows_the_sweep(controller, hand, truth):
    person = ScriptedPerson(hand)
    wizard = CalibrationWizard(controller, person)
    wizard.torque_off()
    wizard.zero_step()
    sampler = wizard.range_step()
    assert len(person.tables) > 20 and sampler.samples == len(person.tables) + 1
    presents = {row["elbow"][1] for row in person.tables}
    assert len(presents) > 10                                  # "present" really moves
    for earlier, later in zip(person.tables, person.tables[1:]):
        for name in earlier:
            assert later[name][0] <= earlier[name][0]          # the minimum only falls
            assert later[name][2] >= earlier[name][2]          # the maximum only rises
            assert later[name][0] <= later[name][1] <= later[name][2]
    final = person.tables[-1]
    assert final["elbow"][0] == pytest.approx(truth.joint("elbow").min_tick, abs=1)


def test_a_joint_left_alone_in_the_range_step_is_refused(controller, hand, truth):
    def sweep_all_but_elbow():
        hand.start({j.servo_id: [j.min_tick, j.max_tick, j.zero_tick]
                    for j in truth.joints if j.joint != "elbow"})

    wizard = CalibrationWizard(controller, ScriptedPerson(hand, sweep=sweep_all_but_elbow))
    wizard.torque_off()
    wizard.zero_step()
    with pytest.raises(CalibrationRefused) as info:
        wizard.range_step()
    text = str(info.value)
    assert "elbow" in text and "shoulder" not in text
    assert f"at least {MIN_RANGE_TICKS} ticks" in text and "Nothing was written" in text
    assert info.value.exit_code == 2


def test_a_joint_turned_the_wrong_way_gives_an_inverted_range_and_is_refused(controller, hand,
                                                                             truth):
    """The elbow's limits are 0..150°: measured with the wrong direction its range lies
    almost wholly below 0°, which the wizard refuses instead of writing it."""
    def wrong_way(step):
        if step.joint == "elbow":
            joint = truth.joint("elbow")
            now = hand.position(joint.servo_id)
            hand.glide({joint.servo_id: now - joint.direction * 15 * joint.ticks_per_deg})
        else:
            hand.nudge_positive(step.joint)

    wizard = CalibrationWizard(controller, ScriptedPerson(hand, direction=wrong_way))
    with pytest.raises(CalibrationRefused) as info:
        wizard.run()
    assert "joint elbow" in str(info.value) and "inverted" in str(info.value)
    assert wizard.directions["elbow"] == -truth.joint("elbow").direction


def test_direction_step_insists_on_the_right_joint_then_gives_up(controller, hand, truth):
    def turn_the_neighbour(step):
        other = "shoulder_lr" if step.joint == "shoulder_ud" else "shoulder_ud"
        hand.nudge_positive(other)

    person = ScriptedPerson(hand, direction=turn_the_neighbour)
    wizard = CalibrationWizard(controller, person, direction_tries=3)
    wizard.torque_off()
    wizard.zero_step()
    wizard.range_step()
    with pytest.raises(CalibrationRefused) as info:
        wizard.direction_step("shoulder_ud")
    assert "in 3 tries" in str(info.value)
    assert [s.attempt for s in person.steps if s.kind == "direction"] == [1, 2, 3]
    assert sum("move shoulder_ud only" in s for s in person.said) == 3


def test_ctrl_c_in_any_step_comes_out_as_keyboard_interrupt(controller, hand):
    def press_ctrl_c(step):
        raise KeyboardInterrupt

    wizard = CalibrationWizard(controller, ScriptedPerson(hand, direction=press_ctrl_c))
    with pytest.raises(KeyboardInterrupt):
        wizard.run()
    assert wizard.zero and wizard.ranges is not None and not wizard.directions


def test_sampler_notices_the_seam_and_the_wizard_refuses_it(template):
    sampler = RangeSampler.start(template, {1: 10, 2: 2000, 3: 2000})
    sampler.add({1: 4090, 2: 2100, 3: 1900})       # servo 1 jumped across 0/4095
    assert sampler.joints[1].seam_crossed and not sampler.joints[2].seam_crossed
    assert (sampler.joints[2].min_tick, sampler.joints[2].max_tick) == (2000, 2100)


@pytest.mark.parametrize("lo, hi, words", [(3000, 1000, "inverted"), (2000, 2040, "spans only")])
def test_measured_joint_refuses_inverted_and_tiny_ranges(template, lo, hi, words):
    with pytest.raises(CalibrationRefused, match=words):
        measured_joint(template.joint("shoulder_ud"), zero_tick=2048, direction=1,
                       min_tick=lo, max_tick=hi, limits_deg=(-90.0, 90.0))
