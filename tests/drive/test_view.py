"""The drive view: a saved screenshot shows the map coloured by perception, not a blank."""

from __future__ import annotations

import numpy as np
import pygame

from mpcshare.drive import drive_session
from mpcshare.drive.view import (
    ARROW_H,
    ARROW_U,
    HITS,
    HOLE_FILL,
    PERCEPTION_COLOURS,
    PLATFORM,
    DriveView,
    perception_classes,
)
from mpcshare.scenario import load_scenario


def _pixels(path):
    img = pygame.image.load(str(path))
    return np.transpose(pygame.surfarray.array3d(img), (1, 0, 2))


def _has(px, colour):
    return bool(np.any(np.all(px == np.array(colour, dtype=px.dtype), axis=-1)))


def test_perception_classes_follow_the_paper():
    sc = load_scenario("paper-obstacles")
    cls = perception_classes(sc.build_world(), sc.laser.height)
    # B: a hole (human only), C: laser only, D: both.
    assert cls == {"B": "human", "C": "laser", "D": "both"}


def test_screenshot_of_a_session_is_not_blank(tmp_path, scripted):
    shot = tmp_path / "view.png"
    drive_session("paper-obstacles", scripted, steps=15, screenshot=shot, window=True,
                  realtime=False)
    assert shot.stat().st_size > 5000
    px = _pixels(shot)
    assert px.shape == (560, 1120, 3)
    colours = np.unique(px.reshape(-1, 3), axis=0)
    assert len(colours) >= 12
    for c in (PERCEPTION_COLOURS["laser"], PERCEPTION_COLOURS["both"], HOLE_FILL, PLATFORM,
              HITS, ARROW_H, ARROW_U):
        assert _has(px, c), c


def test_obstacles_are_drawn_where_they_are_in_their_colours(tmp_path):
    sc = load_scenario("paper-obstacles")
    view = DriveView(sc)
    shot = tmp_path / "start.png"
    drive_session("paper-obstacles", None, steps=0, screenshot=shot, window=False)
    px = _pixels(shot)

    def at(x, y):
        c, r = view.world_to_screen(x, y)
        return tuple(int(v) for v in px[r, c])

    def near(x, y, colour, r=4):
        c, row = view.world_to_screen(x, y)
        return _has(px[row - r:row + r + 1, c - r:c + r + 1], colour)

    assert at(3.5, 0.1) == PERCEPTION_COLOURS["laser"]   # box C, inside
    assert at(1.5, 0.1) == HOLE_FILL                      # hole B, inside
    # Doorway D's walls (under the laser's hits on their face); its gap is open.
    assert near(6.2, 1.0, PERCEPTION_COLOURS["both"])
    assert near(6.2, -1.0, PERCEPTION_COLOURS["both"])
    assert not near(6.2, 0.0, PERCEPTION_COLOURS["both"])
    assert at(0.0, 0.0) in {PLATFORM, (70, 60, 20)}       # the platform at A
