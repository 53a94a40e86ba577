"""The demo's parts without a terminal: the ball's path, the solve-and-move loop, the
comparison."""

from __future__ import annotations

import math

import pytest

from servokin.workflows.demo import (DEFAULT_SOLVERS, ball_path, centre_pose_deg, run_demo,
                                     summarise)


def test_path_is_a_closed_reachable_loop_of_the_asked_size(thesis, calibration):
    path = ball_path(thesis, 12, calibration=calibration)
    assert len(path) == 12
    assert all(thesis.reachable(p) for p in path)
    # Evenly spaced round a loop: no two neighbours (the last and the first included) coincide,
    # and the steps are alike.
    steps = [math.dist(a, b) for a, b in zip(path, path[1:] + path[:1])]
    assert min(steps) > 0.05
    assert max(steps) / min(steps) < 3.0
    # Spread out, not a point: every joint has something to do.
    spans = [max(p[i] for p in path) - min(p[i] for p in path) for i in range(3)]
    assert sorted(spans)[-1] > 1.0


def test_laps_repeat_the_loop(thesis, calibration):
    one = ball_path(thesis, 5, calibration=calibration)
    two = ball_path(thesis, 5, laps=2, calibration=calibration)
    assert two == one + one


@pytest.mark.parametrize("count, laps", [(2, 1), (0, 1), (5, 0)])
def test_path_refuses_degenerate_sizes(thesis, count, laps):
    with pytest.raises(ValueError):
        ball_path(thesis, count, laps=laps)


def test_centre_pose_is_inside_the_calibrated_ranges(thesis, calibration):
    centre = centre_pose_deg(thesis, calibration)
    for angle, joint in zip(centre, calibration.joints):
        lo, hi = joint.angle_range_deg
        assert lo < angle < hi


def test_one_row_per_target_and_solver_in_turn_and_the_arm_follows(controller):
    path = ball_path(controller.arm, 6, calibration=controller.calibration)
    seen = []
    rows = run_demo(controller, path, on_row=seen.append)
    assert rows == seen
    assert [(r.index, r.solver) for r in rows] == [
        (i, s) for i in range(1, 7) for s in DEFAULT_SOLVERS]
    for row in rows:
        assert row.target == pytest.approx(path[row.index - 1])
        assert row.converged and row.moved and row.reached
        assert row.iterations >= 1
        assert row.error <= 0.011   # the arm's tolerance
        # The servos' tip really is at the target (up to rounding to ticks).
        assert row.achieved_error < 0.03
        assert row.solve_s >= 0
    # The present positions after the run are the last row's achieved tip.
    present = controller.present_deg()
    tip = controller.tip_at(present)
    assert tip == pytest.approx(rows[-1].achieved, abs=1e-9)


def test_every_solver_of_a_target_starts_from_the_same_pose(controller):
    """A fair comparison: CCD's move must not give the Jacobian method a head start."""
    path = ball_path(controller.arm, 4, calibration=controller.calibration)
    both = run_demo(controller, path[:1], solvers=("jacobian", "jacobian"))
    assert both[0].iterations == both[1].iterations
    assert both[0].angles_deg == pytest.approx(both[1].angles_deg)


def test_a_solver_that_does_not_converge_moves_nothing(controller):
    before = controller.present_ticks()
    path = ball_path(controller.arm, 3, calibration=controller.calibration)
    rows = run_demo(controller, path[:1], solvers=("jacobian",), max_iter=1)
    assert len(rows) == 1
    row = rows[0]
    assert not row.converged and not row.moved and not row.reached
    assert controller.present_ticks() == before
    assert row.achieved_error > 0.1


def test_summary_counts_and_medians():
    from servokin.workflows.demo import DemoRow

    def row(index, solver, iterations, converged=True, error=0.001):
        return DemoRow(index=index, target=(0, 0, 0), solver=solver, iterations=iterations,
                       error=error, converged=converged, solve_s=iterations * 1e-3,
                       restarts=0, angles_deg=(0, 0, 0), moved=converged, reached=converged,
                       achieved=(0, 0, 0), achieved_error=error)

    rows = [row(1, "ccd", 3), row(1, "jacobian", 20), row(2, "ccd", 5),
            row(2, "jacobian", 40, converged=False, error=0.5), row(3, "ccd", 4)]
    summary = summarise(rows, ["ccd", "jacobian", "dls"])
    assert list(summary) == ["ccd", "jacobian", "dls"]
    ccd, jac = summary["ccd"], summary["jacobian"]
    assert (ccd["runs"], ccd["converged"], ccd["median_iterations"]) == (3, 3, 4)
    assert ccd["median_time_ms"] == pytest.approx(4.0)
    assert (jac["runs"], jac["converged"], jac["success_rate"]) == (2, 1, 0.5)
    assert jac["worst_error"] == 0.5 and jac["mean_iterations"] == 30
    assert summary["dls"]["runs"] == 0
