"""The live plot's window (pyqtgraph on PySide6). Imported only inside the plot process (and by
the plot's tests): nothing in the core imports this module.

One :class:`PlotView` holds, over a rolling time window:

* ``joints``: each joint's goal (dashed) and present angle (solid), one colour per joint;
* ``tip``: the tip's target (dashed) and achieved (solid) x, y, z;
* ``side`` and ``top``: the arm as a stick figure (present pose, dark), the goal pose (dashed,
  orange), the tip and the target (a magenta cross), in the arm's up/forward/side axes; the
  tip's trace over the time window (from the present positions, thin, teal) and a planned
  path when one was given (:meth:`PlotView.set_planned`: dashed, violet);
* ``turn``: the same in a view that turns and zooms (:meth:`PlotView.turn`,
  :meth:`PlotView.zoom`; keys w a s d, z u in the window).

Drawing is driven by a timer (``fps``); a frame is redrawn only when a sample or the camera
changed, and frames are counted when they are really painted.
"""

from __future__ import annotations

import math
import time
from collections import deque
from typing import Callable

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from .drawing import Markers, Trace, ViewWindow, decimate_columns, make_pen
from .geometry import Bounds, Camera, Skeleton, ViewAxes, floor_grid
from .history import History

BACKGROUND = "#ffffff"
FOREGROUND = "#202020"
JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                 "#bcbd22", "#7f7f7f")
TIP_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")     # x, y, z
ARM_COLOUR = "#303030"
BODY_COLOUR = "#b0b0b0"
GOAL_ARM_COLOUR = "#f0a030"
TARGET_COLOUR = "#e0007a"
TIP_MARK_COLOUR = "#00a0a0"
GRID_COLOUR = "#d8d8d8"
PLANNED_COLOUR = "#6a3dd8"      # the planned path (dashed) in the arm views, over the trace
TRACE_COLOUR = "#3cb4b4"        # the achieved tip's trace in the arm views (thin, solid)
PLANNED_WIDTH = 1
TARGET_DASHES = [3.0, 5.0]      # what was asked (dashed) over what was read: less ink
TURN_TITLE = "3-D view"         # its keys are in the window's title: a saved image has none
KEYS_HELP = "keys: w a s d turn the 3-D view, z u zoom, Esc closes"
FIT_PADDING = 0.12              # a saved image's arm views: what was drawn, and this around,
FIT_BELOW = 0.6                 # where that fills less than this of the view in both ways
MAX_TRACE_POINTS = 600          # the trace is thinned to about this many points

CURVE_WIDTH = 1.0
MIN_JOINT_SPAN_DEG = 2.0        # the joint panel's y range never narrows below this
MIN_TIP_SPAN = 0.02             # nor the tip panel's, as a fraction of the arm's size
TURN_STEP_DEG = 5.0
ZOOM_STEP = 1.25
DEFAULT_SIZE = (1400, 820)


def configure() -> None:
    """pyqtgraph's look for servokin (a white background prints and reads well in a README)."""
    pg.setConfigOptions(background=BACKGROUND, foreground=FOREGROUND, antialias=False)


AXIS_STEPS = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def nice_ceiling(value: float) -> float:
    """The smallest of AXIS_STEPS x 10^n that is at least ``value`` (at least 0.1)."""
    value = max(float(value), 0.1)
    exponent = math.floor(math.log10(value))
    for step in AXIS_STEPS:
        candidate = step * 10.0 ** exponent
        if candidate >= value * (1 - 1e-12):
            return candidate
    return 10.0 ** (exponent + 1)


# -- setting up the panels ------------------------------------------------------------------------


def _grid_below(plot) -> None:
    """pyqtgraph's axes draw their grid lines above the data; one-pixel curves running
    along a grid line would vanish under it. Put the axes (and so the grid) below.

    Each axis (its ticks, labels and grid lines) is kept as a pixmap of the screen: it
    changes only with its range, and replaying its drawing every frame cost about a third
    of the window's paint time."""
    for side in ("left", "bottom", "right", "top"):
        axis = plot.getAxis(side)
        axis.setZValue(-1000)
        axis.setCacheMode(QtWidgets.QGraphicsItem.CacheMode.DeviceCoordinateCache)


def _time_panel(plot, window_s: float) -> None:
    plot.showGrid(x=True, y=True, alpha=0.25)
    _grid_below(plot)
    plot.setMenuEnabled(False)
    plot.hideButtons()
    plot.setMouseEnabled(x=False, y=False)
    plot.disableAutoRange()
    # Time runs to 0 at the newest sample, so the x axis never moves: re-laying out the
    # axis ticks on every frame would cost more than drawing the curves.
    plot.setXRange(-window_s, 0.0, padding=0)
    plot.setYRange(-1.0, 1.0, padding=0)


def _curve(plot, colour: str, *, dashed: bool = False, name: str | None = None):
    # One pixel wide: Qt's raster engine draws a 1-pixel ("cosmetic") line on a fast path;
    # a 2-pixel curve took about twice the paint time of everything else on the window.
    # A Trace: the samples come already cut to the window and thinned to the panel's
    # width (decimate), so pyqtgraph's clipping, downsampling and per-paint checks, which
    # cost more per frame than the drawing, have nothing left to do.
    pen = make_pen(colour, CURVE_WIDTH, dashed)
    if dashed:
        # the target over the achieved curve, lighter (short dashes, long gaps): where they
        # agree both show
        pen.setDashPattern(TARGET_DASHES)
    curve = Trace(pen)
    curve.setZValue(1 if dashed else 0)
    plot.addItem(curve)
    if name is not None and plot.legend is not None:
        plot.legend.addItem(curve, name)
    return curve


def _arm_panel(plot, x_span, y_span) -> None:
    plot.setAspectLocked(True)
    plot.setMenuEnabled(False)
    plot.hideButtons()
    plot.showGrid(x=x_span is not None, y=y_span is not None, alpha=0.2)
    _grid_below(plot)
    if x_span is not None:
        plot.setRange(xRange=x_span, yRange=y_span, padding=0)


def _arm_items(plot) -> dict:
    # Trace and Markers rather than PlotDataItem and ScatterPlotItem: these are set
    # every frame, and pyqtgraph's general items spent more time taking the few points
    # in than Qt took to draw them.
    items = {
        # the planned path over the trace: where the arm keeps to it, the trace shows
        # between the dashes
        "trace": Trace(make_pen(TRACE_COLOUR, 1)),
        "planned": Trace(make_pen(PLANNED_COLOUR, PLANNED_WIDTH, dashed=True)),
        "body": Trace(make_pen(BODY_COLOUR, 2), connect="pairs"),
        "goal": Trace(make_pen(GOAL_ARM_COLOUR, 2, dashed=True), connect="pairs"),
        "arm": Trace(make_pen(ARM_COLOUR, 4), connect="pairs"),
        "joints": Markers(9, make_pen(ARM_COLOUR, 1), pg.mkBrush(BACKGROUND)),
        "tip": Markers(11, make_pen(TIP_MARK_COLOUR, 1), pg.mkBrush(TIP_MARK_COLOUR)),
        "target": Markers(16, make_pen(TARGET_COLOUR, 4), None, cross=True),
    }
    for z, item in enumerate(items.values()):
        item.setZValue(z)
        plot.addItem(item)
    return items


class PlotView(ViewWindow):
    """The plot of one arm. Feed it with :meth:`add_samples` (sample tuples, see
    :mod:`servokin.plot.history`); :meth:`refresh` draws what changed (the timer calls it)."""

    def __init__(self, arm, *, joint_names=None, title: str = "servokin", window_s: float = 10.0,
                 tip: str | None = None, fps: float = 60.0, size=DEFAULT_SIZE) -> None:
        configure()
        super().__init__(title=f"{title} — {KEYS_HELP}")   # on the window, never in an image
        self.arm = arm
        self.title = title
        #: the next image is a command's final picture: its arm views fitted to what was drawn
        self.fit_for_save = False
        self.joint_names = tuple(joint_names) if joint_names else tuple(arm.joint_names)
        if len(self.joint_names) != len(arm.joint_names):
            raise ValueError(f"{len(self.joint_names)} joint names for an arm of "
                             f"{len(arm.joint_names)} joints")
        self.history = History(arm, tip=tip, window_s=window_s)
        self.skeleton = Skeleton.of(arm)
        self.axes = ViewAxes.infer(arm)
        self.bounds = Bounds.of(arm)
        self.basis = self.axes.basis()
        self.camera = Camera()
        self.units = arm.units
        self.update_s = 0.0           # time spent preparing frames (setData)
        self.update_cpu_s = 0.0       # the same in this thread's CPU time
        self.updates = 0
        self._drawn_version = -1
        self._camera_dirty = True
        self.live = True              # False: take samples in, draw only when forced (saves)
        self._pending: deque = deque()
        self._y_ranges: dict[str, tuple[float, float]] = {}
        self._shown_s: float | None = None      # seconds the time axes show now
        self._drawn_pose: tuple | None = None
        self.planned: np.ndarray | None = None     # (n, 3) the planned path, arm frame
        self._rates: tuple[float, float] | None = None  # samples and frames per second
        self._planned_dirty = False
        self.resize(*size)
        self._build()
        self._timer = QtCore.QTimer(self)
        self._timer.setTimerType(QtCore.Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self.refresh)
        self.set_fps(fps)

    # -- layout ------------------------------------------------------------------------------

    def _build(self) -> None:
        # The title and the running figures each have a cell of their own: in one label the
        # title ran into the sample count.
        self.title_label = self.addLabel(self.title, row=0, col=0, colspan=2, justify="left")
        self.status = self.addLabel("", row=0, col=2, justify="right", size="8pt")
        units = self.units
        self.plots = {}

        joints = self.addPlot(row=1, col=0, title="joint angles: target (dashed), achieved")
        joints.setLabel("left", "angle", units="°")
        # pyqtgraph scales an axis with units by an SI prefix: a still arm's range of a few
        # millidegrees read "angle (n°)". Degrees are degrees.
        joints.getAxis("left").enableAutoSIPrefix(False)
        joints.setLabel("bottom", "time (0 = newest sample)", units="s")
        joints.getAxis("bottom").enableAutoSIPrefix(False)  # a short run in s, not ms
        _time_panel(joints, self.history.window_s)
        legend = joints.addLegend(offset=(5, 5), labelTextSize="8pt")
        self.goal_curves, self.present_curves = [], []
        for k, name in enumerate(self.joint_names):
            colour = JOINT_COLOURS[k % len(JOINT_COLOURS)]
            self.goal_curves.append(_curve(joints, colour, dashed=True))
            self.present_curves.append(_curve(joints, colour, name=name))
        legend.setBrush(pg.mkBrush(255, 255, 255, 200))
        self.plots["joints"] = joints

        tip = self.addPlot(row=2, col=0, title=f"tip {self.history.tip}: target (dashed), "
                                                "achieved")
        tip.setLabel("left", "position", units=units if units not in ("unit", "") else None)
        tip.getAxis("left").enableAutoSIPrefix(False)       # "mm" must not become "kmm"
        tip.setLabel("bottom", "time (0 = newest sample)", units="s")
        tip.getAxis("bottom").enableAutoSIPrefix(False)
        _time_panel(tip, self.history.window_s)
        tip_legend = tip.addLegend(offset=(5, 5), labelTextSize="8pt")
        tip_legend.setBrush(pg.mkBrush(255, 255, 255, 200))
        self.target_curves, self.achieved_curves = [], []
        for k, axis in enumerate("xyz"):
            self.target_curves.append(_curve(tip, TIP_COLOURS[k], dashed=True))
            self.achieved_curves.append(_curve(tip, TIP_COLOURS[k], name=axis))
        self.plots["tip"] = tip

        up, forward, side = self.axes.up, self.axes.forward, self.axes.side
        side_view = self.addPlot(row=1, col=1, title="side view")
        side_view.setLabel("bottom", self.axes.label(forward))
        side_view.setLabel("left", self.axes.label(up))
        _arm_panel(side_view, self.bounds.span(forward), self.bounds.span(up))
        self.plots["side"] = side_view

        top_view = self.addPlot(row=2, col=1, title="top view")
        top_view.setLabel("bottom", self.axes.label(side))
        top_view.setLabel("left", self.axes.label(forward))
        # seen from above with forward up the screen, the side axis runs right to left
        top_view.invertX(True)
        _arm_panel(top_view, self.bounds.span(side), self.bounds.span(forward))
        self.plots["top"] = top_view

        turn_view = self.addPlot(row=1, col=2, rowspan=2, title=TURN_TITLE)
        turn_view.hideAxis("left")
        turn_view.hideAxis("bottom")
        turn_view.setMouseEnabled(x=False, y=False)
        _arm_panel(turn_view, None, None)
        self.grid_item = Trace(make_pen(GRID_COLOUR, 1), connect="pairs")
        turn_view.addItem(self.grid_item)
        self.grid_item.setZValue(-10)
        self.axis_items = []
        for k in range(3):
            item = Trace(make_pen(TIP_COLOURS[k], 2))
            item.setZValue(-5)
            turn_view.addItem(item)
            self.axis_items.append(item)
        self.plots["turn"] = turn_view

        self.ci.layout.setColumnStretchFactor(0, 5)
        self.ci.layout.setColumnStretchFactor(1, 3)
        self.ci.layout.setColumnStretchFactor(2, 4)
        self._cache_text()

        self.view_items = {name: _arm_items(self.plots[name])
                           for name in ("side", "top", "turn")}
        self._grid = floor_grid(self.bounds, self.axes)
        # Most items change every frame: keeping Qt's spatial index of the scene up to date
        # cost more than the few lookups (mouse hover) it speeds up.
        self.scene().setItemIndexMethod(QtWidgets.QGraphicsScene.ItemIndexMethod.NoIndex)

    def _cache_text(self) -> None:
        """The titles and the status are kept as pixmaps of the screen too: Qt lays out and
        draws text again on every paint (hiding them saved about 2 ms of a 12 ms paint)."""
        cache = QtWidgets.QGraphicsItem.CacheMode.DeviceCoordinateCache
        labels = [self.title_label, self.status] + [p.titleLabel for p in self.plots.values()]
        for label in labels:
            label.item.setCacheMode(cache)
        # The legends lie over the curves, so they are painted again with every frame; a
        # legend's cache does not hold its children (the samples and the names): each its own.
        for plot in self.plots.values():
            if plot.legend is None:
                continue
            plot.legend.setCacheMode(cache)
            for sample, label in plot.legend.items:
                sample.setCacheMode(cache)
                label.item.setCacheMode(cache)

    # -- feeding and drawing -----------------------------------------------------------------

    def set_fps(self, fps: float) -> None:
        fps = float(fps)
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number, not {fps!r}")
        self.fps = fps
        self._timer.start(max(1, int(round(1000.0 / fps))))

    def add_samples(self, samples) -> int:
        """Add sample tuples now (the caller's thread must be this widget's)."""
        return self.history.extend(samples)

    def queue_samples(self, samples) -> None:
        """Hand over samples from any thread; the next frame takes them."""
        self._pending.append(samples)

    def turn(self, d_azimuth_deg: float, d_elevation_deg: float = 0.0) -> None:
        self.camera.turn(float(d_azimuth_deg), float(d_elevation_deg))
        self._camera_dirty = True

    def zoom(self, factor: float) -> None:
        self.camera.scale(float(factor))
        self._camera_dirty = True

    def set_planned(self, points, *, more: bool = False) -> None:
        """Show a planned path in the arm views: ``points`` of shape (n, 3), the tip's
        planned positions in the arm's frame and units, joined by straight lines (empty or
        None: no planned path). ``more``: the points continue the path already shown.
        Raises ValueError for anything but finite 3-D points."""
        if points is None or len(points) == 0:
            if not more:
                self.planned = None
                self._planned_dirty = True
            return
        array = np.asarray(points, dtype=float)
        if array.ndim != 2 or array.shape[1] != 3 or not np.all(np.isfinite(array)):
            raise ValueError("a planned path is a list of finite (x, y, z) points, not an "
                             f"array of shape {array.shape}")
        if more and self.planned is not None:
            array = np.vstack([self.planned, array])
        self.planned = array
        self._planned_dirty = True

    def refresh(self, force: bool = False) -> bool:
        """Take queued samples and redraw what changed; returns whether anything was redrawn."""
        while self._pending:
            self.history.extend(self._pending.popleft())
        if not force and not self.live:
            return False
        if not force and self.history.version == self._drawn_version and \
                not self._camera_dirty and not self._planned_dirty:
            return False
        started, cpu = time.perf_counter(), time.thread_time()
        changed = force or self.history.version != self._drawn_version
        if changed:
            self._draw_curves()
        pose = self._pose_key()
        if force or pose != self._drawn_pose:
            self._draw_arm(("side", "top", "turn"))
        elif self._camera_dirty:
            self._draw_arm(("turn",))
        if force or self._camera_dirty:
            self._draw_turn_frame()     # the floor and the triad move only with the camera
        if changed:
            self._draw_trace(("side", "top", "turn"))
        elif self._camera_dirty:
            self._draw_trace(("turn",))
        if force or self._camera_dirty or self._planned_dirty:
            self._draw_planned(("side", "top", "turn") if force or self._planned_dirty
                               else ("turn",))
        self._planned_dirty = False
        self._drawn_pose = pose
        self._drawn_version = self.history.version
        self._camera_dirty = False
        self.update_s += time.perf_counter() - started
        self.update_cpu_s += time.thread_time() - cpu
        self.updates += 1
        return True

    def _draw_curves(self) -> None:
        h = self.history
        rows = h.visible()
        t = h.time[rows] - h.latest_time
        self._fit_x(float(-t[0]) if len(t) else 0.0, exact=not self.live)
        buckets = max(16, int(self.panel_rect("joints").width()))
        # every curve's samples side by side, thinned in one pass per group: what was asked
        # (goal, target: a column a joint, then the tip's x, y, z), then what was read
        # (present, achieved tip). A group's curves join the samples that have its values:
        # the controller reads the present positions only every few goals.
        groups = ((np.hstack([h.goal[rows], h.target_tip[rows]]),
                   self.goal_curves + self.target_curves),
                  (np.hstack([h.present[rows], h.achieved_tip[rows]]),
                   self.present_curves + self.achieved_curves))
        for data, curves in groups:
            have = np.isfinite(data).all(axis=1)
            if not have.all():
                data = data[have]
                x = t[have]
            else:
                x = t
            for curve, (cx, cy) in zip(curves, decimate_columns(x, data, buckets)):
                curve.setData(cx, cy, finite=True)
        self._fit_y("joints", (h.goal[rows], h.present[rows]), MIN_JOINT_SPAN_DEG)
        self._fit_y("tip", (h.target_tip[rows], h.achieved_tip[rows]),
                    MIN_TIP_SPAN * self.bounds.radius)

    def _fit_x(self, span_s: float, exact: bool = False) -> None:
        """Show the seconds there are, up to the window: a 3 s run fills the panel instead of
        the right 30 % of a 10 s axis. Live, the span grows in steps (AXIS_STEPS x 10^n s),
        so the axis is laid out again only a few times as a run lengthens; a plot drawn only
        to be saved (``exact``) shows exactly the seconds there are."""
        shown = min(self.history.window_s,
                    max(span_s, 1e-3) if exact else nice_ceiling(span_s))
        if shown != self._shown_s:
            self._shown_s = shown
            for name in ("joints", "tip"):
                self.plots[name].setXRange(-shown, 0.0, padding=0)

    def _fit_y(self, name: str, arrays, min_span: float) -> None:
        """Keep the data inside the y range; change the range only when the data leave it or
        shrink to under a third of it (a range that changed every frame would re-lay out the
        axis every frame)."""
        shown = [finite for finite in (data[np.isfinite(data)] for data in arrays) if finite.size]
        if not shown:
            return
        low = float(min(finite.min() for finite in shown))
        high = float(max(finite.max() for finite in shown))
        current = self._y_ranges.get(name)
        # a still arm gets a range of min_span around it, not ticks of 1e-07 degrees
        if high - low < min_span:
            middle = (high + low) / 2
            low, high = middle - min_span / 2, middle + min_span / 2
        span = high - low
        if current is not None:
            c_low, c_high = current
            if c_low <= low and high <= c_high and span > (c_high - c_low) / 3:
                return
        pad = 0.15 * span
        self._y_ranges[name] = (low - pad, high + pad)
        self.plots[name].setYRange(low - pad, high + pad, padding=0)

    def _screen(self, view: str, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Screen x and y of 3D points in one of the arm views."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if view == "side":
            return points[:, self.axes.forward], points[:, self.axes.up]
        if view == "top":
            return points[:, self.axes.side], points[:, self.axes.forward]
        xy = self.camera.project(points, self.basis, self.bounds.center)
        return xy[:, 0], xy[:, 1]

    def _draw_arm(self, views) -> None:
        h = self.history
        present = h.pose_rad("present")
        goal = h.pose_rad("goal")
        if present is None:
            present = goal if goal is not None else list(self.arm.rest_rad)
        fk = self.arm.fk(present)
        parts = {"arm": self.skeleton.link_array(fk), "body": self.skeleton.body_array(fk),
                 "joints": self.skeleton.joint_array(fk),
                 "tip": np.array(list(fk.tips.values()), dtype=float).reshape(-1, 3)}
        if goal is not None and (h.last_present is None or
                                 np.max(np.abs(h.last_goal - h.last_present)) > 0.05):
            parts["goal"] = self.skeleton.link_array(self.arm.fk(goal))
        if h.last_target is not None:
            parts["target"] = np.asarray(h.last_target, dtype=float).reshape(-1, 3)
        # all of a view's points projected at once, then cut back into its items
        names = list(parts)
        points = np.vstack([parts[name] for name in names])
        ends = np.cumsum([len(parts[name]) for name in names])
        for view in views:
            items = self.view_items[view]
            x, y = self._screen(view, points)
            start = 0
            for name, end in zip(names, ends):
                items[name].setData(x[start:end], y[start:end])
                start = end
            for name in ("goal", "target"):
                if name not in parts:
                    items[name].setData([], [])

    def _draw_trace(self, views) -> None:
        """The achieved tip over the time window, through the samples that have one. Thinned
        to every k-th of those counted from the first ever received, so the same samples are
        kept from frame to frame and the trace does not shimmer as the window rolls."""
        h = self.history
        rows = h.visible()
        tips = h.achieved_tip[rows]
        readings = h.readings[rows]
        have = np.isfinite(tips).all(axis=1)
        if not have.all():
            tips, readings = tips[have], readings[have]
        step = max(1, -(-len(tips) // MAX_TRACE_POINTS))
        if step > 1:
            keep = np.flatnonzero(readings % step == 0)
            if len(tips) and (not len(keep) or keep[-1] != len(tips) - 1):
                keep = np.append(keep, len(tips) - 1)            # always up to the newest
            tips = tips[keep]
        for view in views:
            self.view_items[view]["trace"].setData(*self._screen(view, tips), finite=True)

    def _draw_planned(self, views) -> None:
        for view in views:
            item = self.view_items[view]["planned"]
            if self.planned is None:
                item.setData([], [])
            else:
                item.setData(*self._screen(view, self.planned), finite=True)

    def _pose_key(self) -> tuple:
        """What the arm views show: when it has not changed, they are not set again."""
        h = self.history
        return tuple(None if a is None else tuple(a)
                     for a in (h.last_present, h.last_goal, h.last_target))

    def _draw_turn_frame(self) -> None:
        grid, triad = self._grid
        self.grid_item.setData(*self._screen("turn", grid))
        for k, item in enumerate(self.axis_items):
            item.setData(*self._screen("turn", triad[2 * k: 2 * k + 2]))
        half = self.bounds.radius / self.camera.zoom
        self.plots["turn"].setRange(xRange=(-half, half), yRange=(-half, half), padding=0)

    # -- what the tests and the stats read ---------------------------------------------------

    def panel_rect(self, name: str) -> QtCore.QRect:
        """Where a panel's data area (its view box) is, in this widget's pixels."""
        plot = self.plots[name]
        rect = plot.vb.sceneBoundingRect()
        return self.mapFromScene(rect).boundingRect()

    def to_pixel(self, name: str, x: float, y: float) -> tuple[int, int]:
        """Where the data point (x, y) of a panel lands, in this widget's pixels (the
        coordinates of :meth:`image`). For the arm views, x and y are screen coordinates as
        :meth:`screen_xy` gives them."""
        scene = self.plots[name].vb.mapViewToScene(QtCore.QPointF(float(x), float(y)))
        point = self.mapFromScene(scene)
        return point.x(), point.y()

    def screen_xy(self, name: str, points) -> np.ndarray:
        """Shape (n, 2): the panel coordinates of 3D points in an arm view (side, top, turn)."""
        x, y = self._screen(name, points)
        return np.column_stack([x, y])

    def image(self) -> QtGui.QImage:
        """The window as it is drawn now, every sample taken in (works offscreen and when
        hidden)."""
        self.refresh(force=True)
        # the sample count of this very moment: the running figures change once a second,
        # and a saved image must not show the count of up to a second before
        self._show_status()
        if self.fit_for_save:
            self._fit_arm_views()           # a command's final picture: fill the views
        return super().image()

    def _fit_arm_views(self) -> None:
        """The side and top views' ranges around what was drawn (the arm, its trace, the
        planned path, the target), with FIT_PADDING: a path in a corner of the arm's whole
        workspace fills a small part of the view."""
        h = self.history
        parts = [self.skeleton.link_array(self.arm.fk(h.pose_rad("present") or
                                                      h.pose_rad("goal") or
                                                      list(self.arm.rest_rad)))]
        rows = h.visible()
        tips = h.achieved_tip[rows]
        parts.append(tips[np.isfinite(tips).all(axis=1)])
        if self.planned is not None:
            parts.append(self.planned)
        if h.last_target is not None:
            parts.append(np.asarray(h.last_target, dtype=float).reshape(-1, 3))
        points = np.vstack([p.reshape(-1, 3) for p in parts if len(p)])
        for view in ("side", "top"):
            x, y = self._screen(view, points)
            pad = FIT_PADDING * max(float(np.ptp(x)), float(np.ptp(y)), 1e-9)
            x_range = (float(x.min()) - pad, float(x.max()) + pad)
            y_range = (float(y.min()) - pad, float(y.max()) + pad)
            (x0, x1), (y0, y1) = self.plots[view].vb.viewRange()
            # only where it helps: what was drawn fills less than FIT_BELOW of the view
            if (x_range[1] - x_range[0] < FIT_BELOW * (x1 - x0)
                    and y_range[1] - y_range[0] < FIT_BELOW * (y1 - y0)):
                self.plots[view].setRange(xRange=x_range, yRange=y_range, padding=0)

    def show_rates(self, samples_per_s: float, fps: float) -> None:
        """The running figures of the status line (the plot process gives them once a
        second): samples and frames per second."""
        self._rates = (float(samples_per_s), float(fps))
        self._show_status()

    def _show_status(self) -> None:
        h = self.history
        if not self.live or self._rates is None:
            self.set_status(f"{h.received} samples over {h.latest_time:.1f} s")
            return
        samples_per_s, fps = self._rates
        self.set_status(f"{h.received} samples, {samples_per_s:.0f} per second; {fps:.0f} "
                        f"frames per second; last {h.window_s:g} s shown")

    def set_status(self, text: str) -> None:
        self.status.setText(text)

    # -- Qt events ---------------------------------------------------------------------------


    def keyPressEvent(self, event) -> None:
        key = event.text().lower()
        actions: dict[str, Callable[[], None]] = {
            "a": lambda: self.turn(-TURN_STEP_DEG), "d": lambda: self.turn(TURN_STEP_DEG),
            "w": lambda: self.turn(0.0, TURN_STEP_DEG),
            "s": lambda: self.turn(0.0, -TURN_STEP_DEG),
            "z": lambda: self.zoom(ZOOM_STEP), "u": lambda: self.zoom(1.0 / ZOOM_STEP)}
        if key in actions:
            actions[key]()
            return
        if key == "q" or event.key() == QtCore.Qt.Key.Key_Escape:
            self.close_window()
            return
        super().keyPressEvent(event)
