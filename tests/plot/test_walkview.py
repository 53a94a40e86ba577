"""The walk view drawn offscreen: the figure, the ball and the path are where the walk's
numbers put them (pixels sampled at the projected points), and the study's keys act."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")
pytest.importorskip("PySide6")

from pyqtgraph.Qt import QtCore  # noqa: E402
from PySide6.QtTest import QTest  # noqa: E402

from servokin.kinematics import load_arm  # noqa: E402
from servokin.plot import figure  # noqa: E402
from servokin.plot.walkview import WalkView  # noqa: E402
from servokin.workflows.walk import Walk, load_skeletons  # noqa: E402

from .test_window import pixels  # noqa: E402

HUMAN = "calibration/human.toml"
WALK = "calibration/human-walk.keyframes.toml"


def colour_near(image: np.ndarray, xy, colour, radius: int = 2, tolerance: int = 60) -> bool:
    """Whether a pixel within ``radius`` of xy has roughly ``colour`` (shading varies)."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    patch = image[max(y - radius, 0):y + radius + 1, max(x - radius, 0):x + radius + 1]
    return bool(np.any(np.all(np.abs(patch.astype(int) - np.array(colour)) <= tolerance,
                              axis=-1)))


@pytest.fixture
def walk_view(qapp):
    arm = load_arm(HUMAN)
    poses, names = load_skeletons(arm, WALK)
    walk = Walk(arm, poses, skeleton_names=names, ball=(1.4, 5.2, 2.0))
    view = WalkView(walk, size=(900, 700))
    view.show()
    qapp.processEvents()
    yield view
    view.close()
    view.deleteLater()


def test_the_figure_and_the_ball_are_drawn_where_the_walk_puts_them(walk_view):
    walk = walk_view.walk
    walk.move_ball(dx=-1.4, dy=2.3, dz=2.5)     # out of reach: no hand in front of the ball
    walk_view.advance(700)              # on its way along the first side
    assert walk.active is None
    image = pixels(walk_view.image())
    fk = walk.fk()
    head = walk.to_world(fk.tips["head"])[0]
    assert colour_near(image, walk_view.pixel_of(head), figure.SKIN)
    assert colour_near(image, walk_view.pixel_of(walk.ball_world), figure.BALL, tolerance=40)
    # the torso's box around the middle of the body
    chest = walk.to_world([0.0, 5.0, 0.0])[0]
    assert colour_near(image, walk_view.pixel_of(chest), figure.SHIRT)
    # a far corner of the rectangle on the floor (nothing stands in front of it)
    corner = walk.rectangle()[2]
    assert colour_near(image, walk_view.pixel_of(corner), figure.FLOOR, radius=2, tolerance=50)
    # somewhere empty: the background
    assert colour_near(image, (5, image.shape[0] // 2), (255, 255, 255), tolerance=0)


def test_the_figure_moves_on_the_screen_as_it_walks(walk_view):
    walk = walk_view.walk
    walk_view.advance(10)
    before = walk_view.pixel_of(walk.to_world(walk.fk().tips["head"])[0])
    walk_view.advance(1000)             # 5 units along +x
    fk = walk.fk()
    after = walk_view.pixel_of(walk.to_world(fk.tips["head"])[0])
    assert np.hypot(after[0] - before[0], after[1] - before[1]) > 50
    image = pixels(walk_view.image())
    assert colour_near(image, after, figure.SKIN)
    assert not colour_near(image, before, figure.SKIN, radius=1, tolerance=20)


def test_key_1_hides_the_figure_and_the_ball_stays(walk_view, qapp):
    walk = walk_view.walk
    walk.move_ball(dx=-1.4, dy=2.3, dz=2.5)
    walk_view.advance(5)
    head = walk.to_world(walk.fk().tips["head"])[0]
    QTest.keyClick(walk_view, "1")
    assert walk.figure_shown is False
    image = pixels(walk_view.image())
    assert not colour_near(image, walk_view.pixel_of(head), figure.SKIN, tolerance=20)
    assert colour_near(image, walk_view.pixel_of(walk.ball_world), figure.BALL, tolerance=40)


def test_the_studys_keys(walk_view, qapp):
    walk = walk_view.walk
    start = walk.ball.copy()
    QTest.keyClick(walk_view, QtCore.Qt.Key.Key_Left)
    QTest.keyClick(walk_view, QtCore.Qt.Key.Key_Up)
    QTest.keyClick(walk_view, QtCore.Qt.Key.Key_PageUp)
    assert walk.ball - start == pytest.approx([-0.1, 0.1, 0.1])
    QTest.keyClick(walk_view, "2")
    assert walk.method == "jacobian"
    steps = walk.reach_steps
    QTest.keyClick(walk_view, "e")
    assert walk.reach_steps == steps + 1
    azimuth, zoom = walk_view.camera.azimuth_deg, walk_view.camera.zoom
    QTest.keyClick(walk_view, "d")
    QTest.keyClick(walk_view, "z")
    assert walk_view.camera.azimuth_deg == pytest.approx(azimuth + 5.0)
    assert walk_view.camera.zoom == pytest.approx(zoom * 1.25)
    closed = []
    walk_view.window_closed.connect(lambda: closed.append(True))
    QTest.keyClick(walk_view, QtCore.Qt.Key.Key_Escape)
    assert closed == [True]
