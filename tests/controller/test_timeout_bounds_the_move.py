"""--timeout bounds the whole move, sending the goals included: a slow move with a short
timeout stops sending at the timeout and reports that it did not arrive."""

from __future__ import annotations

import pytest


def test_a_slow_move_stops_at_its_timeout(controller, sim, clock):
    elbow = controller.calibration.joint("elbow")
    final = elbow.angle_to_ticks(60.0).ticks
    report = controller.move_joints([0.0, 0.0, 60.0], speed_deg_s=1.0, timeout_s=0.5)
    assert not report.reached and not report.arrived
    assert report.duration_s <= 0.5 + 2 / controller.rate_hz
    # the servo was never sent the final goal: it holds the last one sent
    servo = sim.servo(elbow.servo_id)
    assert servo.goal != final
    assert report.commanded_ticks[elbow.servo_id] == servo.goal


@pytest.mark.parametrize("timeout", [0.0, -1.0, float("nan"), float("inf")])
def test_a_timeout_that_is_not_a_positive_number_is_refused(controller, timeout):
    from servokin.errors import InvalidTargetError

    with pytest.raises(InvalidTargetError, match="timeout"):
        controller.move_joints([0.0, 0.0, 10.0], timeout_s=timeout)
