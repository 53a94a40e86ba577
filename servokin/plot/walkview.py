"""The walk view (pyqtgraph on PySide6): the study's figure walking its rectangle, the ball, the
hands' paths, in a view that turns and zooms. Imported only inside the plot process (and by the
plot's tests).

OpenGL (``pyqtgraph.opengl``) would need a GL context, which Qt's offscreen platform (tests,
``--save-plot`` without a display) does not give; so the view is drawn with Qt's painter in
the same orthographic projection as the live plot's turnable view (:class:`Camera`): every
solid is projected, sorted far to near and painted in that order (the painter's algorithm), a
cylinder as a thick line with round ends (what an orthographic cylinder looks like from the
side), a sphere as a shaded disc, a box as its faces that look towards the camera. One item
paints the whole scene, so a frame is one paint of one item, whatever the figure holds.

Keys (the study's): arrow keys move the ball left/right and up/down, Page Up/Page Down away
and nearer (in the figure's frame); 2 toggles CCD / the Jacobian; e is one reaching step;
space stops or resumes reaching every frame; 1 shows or hides the figure; w a s d turn the
view, z u zoom; p pauses the walk; Esc (or q) closes the window.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from ..workflows.walk import BALL_STEP
from .drawing import ViewWindow
from .figure import (BOX_FACES, LEFT_PATH, RIGHT_PATH, Cylinder, Sphere, box_corners,
                     walk_scene)
from .geometry import Camera

BACKGROUND = "#ffffff"
TURN_STEP_DEG = 5.0
ZOOM_STEP = 1.25
DEFAULT_SIZE = (1000, 760)
LIGHT = np.array([0.35, 0.8, 0.5]) / np.linalg.norm([0.35, 0.8, 0.5])   # floor frame
# The floor's frame as the camera's (forward, side, up) rows: the figure faces +z, its left is
# +x, y is up; side = up x forward keeps the view from being a mirror image.
FLOOR_BASIS = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
FIGURE_HEIGHT = 8.5
ORIGIN = QtCore.QPointF(0.0, 0.0)
STATUS_PERIOD_S = 0.25      # the status line's text changes at most this often while running
KEYS_HELP = ("keys: arrows, Page Up/Down move the ball; 2 CCD/Jacobian; e one step; space "
             "reaching on/off; 1 figure; w a s d turn, z u zoom; p pause; Esc quits")


def hand_legend() -> str:
    """The legend of the hands' colours (their paths, and the targets each takes), as the
    rich text of a label."""
    def swatch(colour) -> str:
        return f"<span style='color: #{colour[0]:02x}{colour[1]:02x}{colour[2]:02x}'>■</span>"

    return (f"{swatch(LEFT_PATH)} left hand: its path and the targets it takes &nbsp; "
            f"{swatch(RIGHT_PATH)} right hand")


def _shade(colour, factor: float) -> QtGui.QColor:
    r, g, b = (max(0, min(255, int(c * factor))) for c in colour[:3])
    return QtGui.QColor(r, g, b)


SHADE_STEPS = 64        # shading is quantised to this many levels, so pens can be kept


class PaintCache:
    """The Qt pens and brushes of a scene, made once per colour, width and shade and then
    reused: building them for every solid of every frame cost more than painting them. A
    sphere's gradient is made about the origin (the paint moves the painter to the sphere)."""

    def __init__(self) -> None:
        self._pens: dict = {}
        self._brushes: dict = {}

    def pen(self, colour, factor: float, width: float, *, round_cap: bool = False,
            cosmetic: bool = False) -> QtGui.QPen:
        level = round(factor * SHADE_STEPS)
        key = (tuple(colour[:3]), level, round(width, 4), round_cap, cosmetic)
        pen = self._pens.get(key)
        if pen is None:
            pen = QtGui.QPen(_shade(colour, level / SHADE_STEPS), width)
            if round_cap:
                pen.setCapStyle(QtCore.Qt.PenCapStyle.RoundCap)
            pen.setCosmetic(cosmetic)
            self._pens[key] = pen
        return pen

    def flat(self, colour, factor: float) -> QtGui.QColor:
        level = round(factor * SHADE_STEPS)
        key = ("flat", tuple(colour[:3]), level)
        brush = self._brushes.get(key)
        if brush is None:
            brush = self._brushes[key] = _shade(colour, level / SHADE_STEPS)
        return brush

    def sphere(self, colour, radius: float) -> QtGui.QBrush:
        key = ("sphere", tuple(colour[:3]), round(radius, 6))
        brush = self._brushes.get(key)
        if brush is None:
            r = radius
            gradient = QtGui.QRadialGradient(QtCore.QPointF(-0.35 * r, 0.35 * r), 1.3 * r)
            gradient.setColorAt(0.0, _shade(colour, 1.25))
            gradient.setColorAt(1.0, _shade(colour, 0.6))
            brush = self._brushes[key] = QtGui.QBrush(gradient)
        return brush


class SceneItem(QtWidgets.QGraphicsObject):
    """Paints one scene in a view box's coordinates. :meth:`set_scene` projects it once (every
    point through one matrix product) into ready-made Qt objects, sorted far to near; a paint
    only hands those to the painter."""

    def __init__(self) -> None:
        super().__init__()
        self._ops: list = []
        self._rect = QtCore.QRectF(-1e3, -1e3, 2e3, 2e3)
        self._cache = PaintCache()

    def set_scene(self, scene: dict, project, towards: np.ndarray) -> None:
        solids = scene["solids"]
        # Every point of the scene in one array, projected and depth-measured at once.
        chunks = []
        for solid in solids:
            if isinstance(solid, Cylinder):
                chunks.append(np.vstack([solid.start, solid.end]))
            elif isinstance(solid, Sphere):
                chunks.append(solid.center[None, :])
            else:
                chunks.append(box_corners(solid))
        lines = ([scene["floor"]] if scene["floor"] is not None else []) + list(scene["paths"])
        points = np.vstack(chunks + [line.points for line in lines]) if chunks or lines \
            else np.zeros((0, 3))
        xy = project(points)
        depth = points @ towards
        ops, at = [], 0
        for solid, chunk in zip(solids, chunks):
            n = len(chunk)
            key = float(depth[at:at + n].mean())
            if solid is scene["ball"]:
                key -= 1e-3     # a little behind: a hand holding the ball is drawn over it
            ops.append((key, self._solid_op(solid, xy[at:at + n], towards, self._cache)))
            at += n
        ops.sort(key=lambda op: op[0])
        line_ops = []
        for line in lines:
            n = len(line.points)
            path = pg.arrayToQPath(xy[at:at + n, 0], xy[at:at + n, 1])
            pen = self._cache.pen(line.colour, 1.0, line.width_px, cosmetic=True)
            line_ops.append(("path", pen, path))
            at += n
        # the floor under everything, the hands' paths over everything
        self._ops = line_ops[:1] + [op for _, op in ops] + line_ops[1:]
        self.update()

    @staticmethod
    def _solid_op(solid, xy: np.ndarray, towards: np.ndarray, cache: PaintCache):
        if isinstance(solid, Cylinder):
            axis = solid.end - solid.start
            length = float(np.linalg.norm(axis))
            # lit from LIGHT: a limb across the light is brighter than one along it
            lit = 0.65 + 0.35 * math.sqrt(max(0.0, 1.0 - (float(axis @ LIGHT) / length) ** 2))
            pens = [cache.pen(solid.colour, factor, width, round_cap=True)
                    for width, factor in ((2 * solid.radius, 0.7 * lit),
                                          (1.2 * solid.radius, lit))]
            return ("line", pens, QtCore.QPointF(*xy[0]), QtCore.QPointF(*xy[1]))
        if isinstance(solid, Sphere):
            x, y = xy[0]
            return ("disc", cache.sphere(solid.colour, solid.radius), QtCore.QPointF(x, y),
                    solid.radius)
        faces = []
        for indices, axis, sign in BOX_FACES:
            normal = sign * solid.half_axes[axis]
            norm = float(np.linalg.norm(normal))
            if norm == 0 or float(normal @ towards) <= 0:
                continue                        # faces away from the camera
            lit = 0.55 + 0.45 * max(0.0, float(normal @ LIGHT) / norm)
            polygon = QtGui.QPolygonF([QtCore.QPointF(*xy[i]) for i in indices])
            faces.append((cache.flat(solid.colour, lit), polygon))
        return ("box", cache.pen(solid.colour, 0.5, 0), faces)

    def boundingRect(self) -> QtCore.QRectF:
        return self._rect

    def paint(self, painter: QtGui.QPainter, option, widget=None) -> None:
        no_pen = QtCore.Qt.PenStyle.NoPen
        no_brush = QtCore.Qt.BrushStyle.NoBrush
        antialias = QtGui.QPainter.RenderHint.Antialiasing
        for op in self._ops:
            kind = op[0]
            if kind == "line":
                painter.setRenderHint(antialias, True)
                for pen in op[1]:
                    painter.setPen(pen)
                    painter.drawLine(op[2], op[3])
            elif kind == "disc":
                # the cached gradient is about the origin: move there
                painter.setRenderHint(antialias, True)
                painter.setPen(no_pen)
                painter.setBrush(op[1])
                painter.translate(op[2])
                painter.drawEllipse(ORIGIN, op[3], op[3])
                painter.translate(-op[2])
            elif kind == "box":
                painter.setRenderHint(antialias, True)
                painter.setPen(op[1])
                for brush, polygon in op[2]:
                    painter.setBrush(brush)
                    painter.drawPolygon(polygon)
            else:
                # one-pixel lines without antialiasing take Qt's fast path: the hands' paths
                # hold thousands of points
                painter.setRenderHint(antialias, False)
                painter.setPen(op[1])
                painter.setBrush(no_brush)
                painter.drawPath(op[2])


class WalkView(ViewWindow):
    """The walk of one :class:`~servokin.workflows.walk.Walk`. With ``fps`` the view steps the
    walk and redraws on its own timer; without, :meth:`advance` steps it (headless runs)."""

    def __init__(self, walk, *, title: str = "servokin walk", size=DEFAULT_SIZE) -> None:
        pg.setConfigOptions(background=BACKGROUND, foreground="#202020", antialias=True)
        super().__init__(title=title)
        self.walk = walk
        self.title = title
        self.camera = Camera(azimuth_deg=35.0, elevation_deg=25.0)
        self.update_cpu_s = 0.0
        self.update_s = 0.0       # stepping the walk and building the scene
        self.updates = 0
        self.paused = False
        self._status_at = -math.inf
        self._dirty = True
        self.resize(*size)
        self.header = self.addLabel(title, row=0, col=0)
        self.box = self.addViewBox(row=1, col=0, lockAspect=True, enableMouse=False)
        self.box.setMenuEnabled(False)
        self.item = SceneItem()
        self.box.addItem(self.item)
        self.status = self.addLabel("", row=2, col=0)
        # which colour is which hand: on the screen and in a saved image alike
        self.addLabel(hand_legend(), row=3, col=0, size="8pt")
        # the keys only on the screen: in a saved image they mean nothing
        self.keys = self.addLabel(KEYS_HELP, row=4, col=0, size="8pt")
        width, depth = walk.width, walk.depth
        self.center = np.array([0.0, FIGURE_HEIGHT / 2.5, 0.0])
        self.radius = 0.42 * math.hypot(width + 4.0, depth + 4.0, FIGURE_HEIGHT)
        self._timer = QtCore.QTimer(self)
        self._timer.setTimerType(QtCore.Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self.advance)
        self.redraw()

    # -- driving ----------------------------------------------------------------------------

    def start(self, fps: float) -> None:
        """Step and redraw ``fps`` times a second (the study's frames)."""
        self._timer.start(max(1, int(round(1000.0 / float(fps)))))

    def stop(self) -> None:
        self._timer.stop()

    def advance(self, frames: int = 1) -> None:
        started, cpu = time.perf_counter(), time.thread_time()
        if not self.paused:
            self.walk.step(frames)
            self._dirty = True
        if self._dirty:                 # paused: only a key changes what is shown
            self.redraw(timed=False)
        self.update_s += time.perf_counter() - started
        self.update_cpu_s += time.thread_time() - cpu
        self.updates += 1

    def redraw(self, timed: bool = True) -> None:
        """Build the scene again. ``timed=False`` (the timer's frames): the status line's
        text is set at most every STATUS_PERIOD_S (laying the text out again each frame
        cost as much as painting the figure); otherwise (a key, a save) at once."""
        started, cpu = time.perf_counter(), time.thread_time()
        self._dirty = False
        self.item.set_scene(walk_scene(self.walk), self.project, self.towards())
        half = self.radius / self.camera.zoom
        self.box.setRange(xRange=(-half, half), yRange=(-half, half), padding=0)
        if timed or started - self._status_at >= STATUS_PERIOD_S:
            self._status_at = started
            self.status.setText(self.describe())
        if timed:
            self.update_s += time.perf_counter() - started
            self.update_cpu_s += time.thread_time() - cpu

    def image(self) -> QtGui.QImage:
        """The view as drawn now, without the key help (a saved image has no keys)."""
        self.keys.setText("")
        try:
            return super().image()
        finally:
            self.keys.setText(KEYS_HELP)

    def describe(self) -> str:
        w = self.walk
        place = w.placement
        start, end, fraction = w.skeleton_now
        hand = w.active or "neither arm (the ball is out of reach)"
        error = "" if w.active is None else f", {w.hand_error(w.active):.3f} away"
        return (f"frame {w.frame}, timer {w.timer:g}: {start} -> {end} {fraction:.0%}; walked "
                f"{w.distance:.2f} of {2 * (w.width + w.depth):g} (corner {place.corners}); "
                f"{w.method}: {hand}{error}")

    # -- projection -------------------------------------------------------------------------

    def towards(self) -> np.ndarray:
        return self.camera.screen_axes(FLOOR_BASIS)[2]

    def project(self, points) -> np.ndarray:
        """Shape (n, 2): view-box coordinates of floor-frame points of shape (n, 3)."""
        return self.camera.project(points, FLOOR_BASIS, self.center)

    def to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """Where view-box point (x, y) lands in this widget's pixels (those of :meth:`image`)."""
        scene = self.box.mapViewToScene(QtCore.QPointF(float(x), float(y)))
        point = self.mapFromScene(scene)
        return point.x(), point.y()

    def pixel_of(self, point) -> tuple[float, float]:
        """Where a floor-frame point lands in this widget's pixels."""
        (x, y), = self.project(np.asarray(point, dtype=float).reshape(1, 3))
        return self.to_pixel(x, y)

    def turn(self, d_azimuth_deg: float, d_elevation_deg: float = 0.0) -> None:
        self.camera.turn(float(d_azimuth_deg), float(d_elevation_deg))
        self._changed()

    def zoom(self, factor: float) -> None:
        self.camera.scale(float(factor))
        self._changed()

    def _changed(self) -> None:
        """Something the scene shows changed (a key, the camera): while the timer runs, its
        next frame draws it (one scene a tick, however many keys came); else draw now."""
        self._dirty = True
        if not self._timer.isActive():
            self.redraw()

    # -- saving -----------------------------------------------------------------------------

    # -- Qt events --------------------------------------------------------------------------


    def keyPressEvent(self, event) -> None:
        key = event.key()
        Key = QtCore.Qt.Key
        w = self.walk
        moves = {Key.Key_Left: (-BALL_STEP, 0, 0), Key.Key_Right: (BALL_STEP, 0, 0),
                 Key.Key_Up: (0, BALL_STEP, 0), Key.Key_Down: (0, -BALL_STEP, 0),
                 Key.Key_PageUp: (0, 0, BALL_STEP), Key.Key_PageDown: (0, 0, -BALL_STEP)}
        text = event.text().lower()
        if key in moves:
            w.move_ball(*moves[key])
        elif text == "2":
            w.toggle_method()
        elif text == "e":
            w.one_step()
        elif text == " ":
            w.toggle_reaching()
        elif text == "1":
            w.toggle_figure()
        elif text == "p":
            self.paused = not self.paused
        elif text in ("a", "d", "w", "s"):
            self.camera.turn(*{"a": (-TURN_STEP_DEG, 0.0), "d": (TURN_STEP_DEG, 0.0),
                               "w": (0.0, TURN_STEP_DEG), "s": (0.0, -TURN_STEP_DEG)}[text])
        elif text in ("z", "u"):
            self.camera.scale(ZOOM_STEP if text == "z" else 1.0 / ZOOM_STEP)
        elif text == "q" or key == Key.Key_Escape:
            self.close_window()
            return
        else:
            super().keyPressEvent(event)
            return
        self._changed()
