"""What the plot's windows draw with and share (pyqtgraph on PySide6; imported only inside the
plot process and by the plot's tests).

* :func:`decimate`, :func:`decimate_columns`: many samples thinned to what a panel of so many
  pixels can show, peaks kept;
* :class:`Trace` and :class:`Markers`: a line and a few markers that skip the bookkeeping
  pyqtgraph's own items do at every paint;
* :class:`ViewWindow`: the window both views are (frames counted when really painted, closing
  only hides, atomic PNGs).
"""

from __future__ import annotations

import time

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets


def decimate(x: np.ndarray, y: np.ndarray, buckets: int) -> tuple[np.ndarray, np.ndarray]:
    """At most about ``2 * buckets`` points that draw like ``(x, y)`` on a panel ``buckets``
    pixels wide: each run of samples keeps its lowest and its highest point, in their order
    (a peak is never lost); a run of NaN stays NaN (a gap). Fewer points pass unchanged."""
    if len(y) // buckets < 3:
        return x, y
    return decimate_columns(x, np.asarray(y, dtype=float)[:, None], buckets)[0]


def decimate_columns(x: np.ndarray, ys: np.ndarray, buckets: int) -> list:
    """:func:`decimate` of every column of ``ys`` (shape (n, k)) against the same ``x``
    (shape (n,)) in one pass: a list of k ``(x, y)`` pairs."""
    n, k = ys.shape
    per = n // buckets
    if per < 3:
        return [(x, ys[:, j]) for j in range(k)]
    whole = per * buckets
    block = ys[:whole].reshape(buckets, per, k)
    missing = np.isnan(block)
    low = np.where(missing, np.inf, block).argmin(axis=1)           # (buckets, k)
    high = np.where(missing, -np.inf, block).argmax(axis=1)
    base = (np.arange(buckets) * per)[:, None]
    # each bucket's two kept rows in their order: (buckets, 2, k) -> (2 * buckets, k)
    index = np.stack([base + np.minimum(low, high), base + np.maximum(low, high)],
                     axis=1).reshape(2 * buckets, k)
    gaps = np.repeat(missing.all(axis=1), 2, axis=0)
    columns = []
    for j in range(k):
        keep_y = np.concatenate([ys[index[:, j], j], ys[whole:, j]])
        keep_y[:2 * buckets][gaps[:, j]] = np.nan
        columns.append((np.concatenate([x[index[:, j]], x[whole:]]), keep_y))
    return columns


def make_pen(colour: str, width: float = 2.0, dashed: bool = False):
    pen = pg.mkPen(colour, width=width)
    if dashed:
        pen.setStyle(QtCore.Qt.PenStyle.DashLine)
    return pen


class PixelPadded(pg.GraphicsObject):
    """An item whose drawing reaches a few pixels beyond its data (a pen's width, a marker's
    size): the size of a pixel in its coordinates is asked of the view only when the view's
    transform changes, not on every one of the scene's many bounding-rectangle calls a frame
    (pyqtgraph's pixelSize() took more time per frame than the drawing)."""

    _pixel: tuple[float, float] | None = None

    def _pixel_pad(self, pixels: float) -> tuple[float, float]:
        if self._pixel is None:
            px, py = self.pixelSize()
            self._pixel = (px or 0.0, py or 0.0)
        return pixels * self._pixel[0], pixels * self._pixel[1]

    def viewTransformChanged(self) -> None:
        self.prepareGeometryChange()
        self._pixel = None


class Trace(PixelPadded):
    """A line through many points with one cosmetic pen (its width in pixels at any zoom):
    what ``PlotCurveItem`` draws for a line, without its bookkeeping at every paint (bounds
    and paths checked again, pixel sizes asked), which cost more than Qt's drawing.

    ``connect``: ``"finite"`` (a NaN breaks the line: a gap) or ``"pairs"`` (separate
    segments, points 0-1, 2-3, ...). A legend reads ``opts`` for its sample."""

    def __init__(self, pen, *, connect: str = "finite") -> None:
        super().__init__()
        self.pen = QtGui.QPen(pen)
        self.pen.setCosmetic(True)
        self.opts = {"pen": self.pen, "antialias": False}
        self.connect = connect
        self._x = self._y = np.zeros(0)
        self._path = QtGui.QPainterPath()
        self._bounds = QtCore.QRectF()

    def setData(self, x=(), y=(), *, finite: bool = False) -> None:
        """The points (two equal-length sequences, view coordinates); NaN makes a gap.
        ``finite=True``: the caller knows every point is finite (the check is skipped)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.shape != y.shape:
            raise ValueError(f"x and y differ in length: {x.shape} and {y.shape}")
        self.prepareGeometryChange()
        self._x, self._y = x, y
        if not len(x):
            self._path = QtGui.QPainterPath()
        elif finite and self.connect == "finite":
            self._path = pg.arrayToQPath(x, y, connect="all", finiteCheck=False)
        else:
            self._path = pg.arrayToQPath(x, y, connect=self.connect)
        # Qt's bounds of the path leave out the points a gap skipped
        self._bounds = self._path.boundingRect()
        self.update()

    def setPen(self, pen) -> None:
        self.pen = QtGui.QPen(pg.mkPen(pen))
        self.pen.setCosmetic(True)
        self.opts["pen"] = self.pen
        self.update()

    def getData(self) -> tuple[np.ndarray, np.ndarray]:
        """The points last set: x and y, each of shape (n,)."""
        return self._x, self._y

    def dataBounds(self, ax: int, frac: float = 1.0, orthoRange=None):
        if self._path.isEmpty():
            return None, None
        r = self._bounds
        return (r.left(), r.right()) if ax == 0 else (r.top(), r.bottom())

    def boundingRect(self) -> QtCore.QRectF:
        if self._path.isEmpty():
            return QtCore.QRectF()
        pad_x, pad_y = self._pixel_pad(max(1.0, self.pen.widthF()))
        return self._bounds.adjusted(-pad_x, -pad_y, pad_x, pad_y)

    def paint(self, painter: QtGui.QPainter, option, widget=None) -> None:
        if self._path.isEmpty():
            return
        # without antialiasing, a one-pixel line takes the raster engine's fast path
        painter.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, False)
        painter.setPen(self.pen)
        painter.drawPath(self._path)


class Markers(PixelPadded):
    """Round markers (or crosses) of a fixed size in pixels at points in a view box's
    coordinates: what ScatterPlotItem draws for a few points, without its per-point records."""

    def __init__(self, size_px: float, pen, brush, *, cross: bool = False) -> None:
        super().__init__()
        self.size_px = float(size_px)
        self.pen = QtGui.QPen(pen)
        self.pen.setCosmetic(True)
        self.brush = brush
        self.cross = cross
        self._points: list = []
        self._rect = QtCore.QRectF()

    def setData(self, x=(), y=()) -> None:
        self.prepareGeometryChange()
        self._points = [QtCore.QPointF(float(a), float(b)) for a, b in zip(x, y)]
        if self._points:
            xs = [p.x() for p in self._points]
            ys = [p.y() for p in self._points]
            self._rect = QtCore.QRectF(min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys))
        else:
            self._rect = QtCore.QRectF()
        self.update()

    def points(self) -> list[tuple[float, float]]:
        return [(p.x(), p.y()) for p in self._points]

    def boundingRect(self) -> QtCore.QRectF:
        if not self._points:
            return QtCore.QRectF()
        # the markers reach size_px / 2 beyond their points, whatever the zoom
        pad_x, pad_y = self._pixel_pad(self.size_px)
        return self._rect.adjusted(-pad_x, -pad_y, pad_x, pad_y)

    def paint(self, painter: QtGui.QPainter, option, widget=None) -> None:
        if not self._points:
            return
        transform = painter.transform()
        painter.resetTransform()
        painter.setPen(self.pen)
        half = self.size_px / 2
        if self.cross:
            for point in self._points:
                at = transform.map(point)
                painter.drawLine(QtCore.QPointF(at.x() - half, at.y() - half),
                                 QtCore.QPointF(at.x() + half, at.y() + half))
                painter.drawLine(QtCore.QPointF(at.x() - half, at.y() + half),
                                 QtCore.QPointF(at.x() + half, at.y() - half))
        else:
            painter.setBrush(self.brush)
            for point in self._points:
                painter.drawEllipse(transform.map(point), half, half)
        painter.setTransform(transform)


class ViewWindow(pg.GraphicsLayoutWidget):
    """What the plot's windows share: frames counted when really painted, with their wall and
    CPU time; closing only hides (the samples stay for a save); atomic PNGs of :meth:`image`."""

    window_closed = QtCore.Signal()

    def __init__(self, *, title: str) -> None:
        super().__init__(show=False, title=title)
        self.frames = 0               # frames painted
        self.paint_s = 0.0            # the wall time spent painting them
        self.paint_cpu_s = 0.0        # the same in this thread's CPU time (load does not add)

    def paintEvent(self, event) -> None:
        started, cpu = time.perf_counter(), time.thread_time()
        super().paintEvent(event)
        self.paint_s += time.perf_counter() - started
        self.paint_cpu_s += time.thread_time() - cpu
        self.frames += 1

    def image(self) -> QtGui.QImage:
        """The window as it is drawn now (works offscreen and when hidden)."""
        QtWidgets.QApplication.processEvents()
        return self.grab().toImage()

    def save_png(self, path) -> None:
        """Write the view to a PNG, atomically, as servokin writes every file
        (:func:`servokin.fileio.atomic_write_bytes`: an unpredictable temporary name beside
        it, then renamed; a device or FIFO at ``path`` refused)."""
        from pathlib import Path

        from ..fileio import atomic_write_bytes

        folder = Path(path).expanduser().absolute().parent
        if not folder.is_dir():            # a plot makes no folders (check_save_path said so)
            raise FileNotFoundError(f"the folder {folder} does not exist")
        data = QtCore.QByteArray()
        buffer = QtCore.QBuffer(data)
        buffer.open(QtCore.QIODevice.OpenModeFlag.WriteOnly)
        if not self.image().save(buffer, "PNG"):
            raise OSError(f"Qt could not encode the plot as PNG for {path}")
        buffer.close()
        atomic_write_bytes(path, bytes(data.data()))

    def close_window(self) -> None:
        """Take the window off the screen as a user closing it would, keeping everything for
        a later save. (pyqtgraph's ``close()`` clears the scene: only for the very end.)"""
        if self.isVisible():
            self.hide()
        self.window_closed.emit()

    def closeEvent(self, event) -> None:
        # The window manager's close button: hide, do not destroy (a save may follow).
        event.ignore()
        self.close_window()
