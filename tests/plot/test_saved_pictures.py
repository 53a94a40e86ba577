"""What a saved picture shows: no key help (it means nothing in a file), a legend of which
colour is which hand in the walk, the targets (dashed, lighter) over the achieved curves, the
planned path dashed over the trace, and the arm views fitted to what was drawn."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")
pytest.importorskip("PySide6")

from servokin.plot import drawing  # noqa: E402
from servokin.plot import window as plot_window  # noqa: E402
from servokin.plot.protocol import sample_tuple  # noqa: E402

from .test_walkview import walk_view  # noqa: E402,F401
from .test_window_fit import saved_view  # noqa: E402,F401


def _texts_at_grab(monkeypatch, view, read):
    """What ``read(view)`` gives while the image is being grabbed."""
    seen = []
    real = drawing.ViewWindow.image

    def grab(self):
        seen.append(read(self))
        return real(self)

    monkeypatch.setattr(drawing.ViewWindow, "image", grab)
    view.image()
    return seen[0]


def test_a_saved_plot_has_no_key_help(saved_view, stream):
    saved_view.add_samples([sample_tuple(s) for s in stream])
    saved_view.image()
    shown = [item.text for item in saved_view.ci.items if hasattr(item, "text")]
    shown += [plot.titleLabel.text for plot in saved_view.plots.values()]
    assert not any("w a s d" in text for text in shown)
    assert "w a s d" in saved_view.windowTitle()       # the window's title bar says them


def test_a_saved_walk_has_no_key_help_and_a_legend_of_the_hands(monkeypatch, walk_view):
    keys = _texts_at_grab(monkeypatch, walk_view, lambda v: v.keys.text)
    assert keys == ""
    labels = " ".join(item.text for item in walk_view.ci.items if hasattr(item, "text"))
    assert "left hand" in labels and "right hand" in labels
    assert "Esc quits" in walk_view.keys.text


def test_targets_are_drawn_over_the_achieved_curves_and_lighter(saved_view):
    for dashed, solid in zip(saved_view.goal_curves + saved_view.target_curves,
                             saved_view.present_curves + saved_view.achieved_curves):
        assert dashed.zValue() > solid.zValue()
        pattern = dashed.opts["pen"].dashPattern()       # less ink than the default dashes
        assert pattern and pattern[1] > pattern[0]
        assert dashed.opts["pen"].color() == solid.opts["pen"].color()


def test_the_planned_path_is_dashed_over_the_trace_in_its_own_colour(saved_view):
    items = saved_view.view_items["side"]
    planned, trace = items["planned"].opts["pen"], items["trace"].opts["pen"]
    assert items["planned"].zValue() > items["trace"].zValue()
    assert planned.color() != trace.color() and planned.style() != trace.style()


def test_a_saved_plot_fits_its_arm_views_to_what_was_drawn(saved_view, stream):
    saved_view.fit_for_save = True                 # as the plot process sets it for a save
    before = saved_view.plots["side"].vb.viewRange()
    saved_view.add_samples([sample_tuple(s) for s in stream])
    saved_view.image()
    after = saved_view.plots["side"].vb.viewRange()
    width = lambda r: r[0][1] - r[0][0]                    # noqa: E731
    assert width(after) < width(before)
    drawn = saved_view.screen_xy("side", np.array([s.tip for s in stream]))
    (x0, x1), (y0, y1) = after
    assert x0 <= drawn[:, 0].min() and drawn[:, 0].max() <= x1
    assert y0 <= drawn[:, 1].min() and drawn[:, 1].max() <= y1
