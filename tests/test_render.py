"""The still picture of an episode (beyond_grid.render.Painter.story): the
whole episode at once, not its last frame."""
from __future__ import annotations

import numpy as np
from PIL import Image

from beyond_grid.engines import load_game
from beyond_grid.render import DEATH, GAIN, START, record


def _has(img: np.ndarray, colour) -> int:
    return int(np.all(img == np.array(colour, dtype=np.uint8), axis=-1).sum())


def test_a_still_picture_marks_where_the_player_died(tmp_path):
    game = load_game("MouseCats")
    info = record(game, game.compile("(go (dir self))"), 1, tmp_path / "a.png")
    assert info["frames"] < 3600               # the episode ends with the mouse
    img = np.asarray(Image.open(tmp_path / "a.png").convert("RGB"))
    assert _has(img, DEATH) > 20              # the cross
    assert _has(img, START) > 5               # the ring where the path starts


def test_a_still_picture_shows_the_path_over_time_and_the_scores(tmp_path):
    game = load_game("ButtonCheese")
    info = record(game, game.compile(game.spec.policies["reference"]), 1, tmp_path / "b.png")
    assert info["frames"] == 3600 and info["score"] > 0
    img = np.asarray(Image.open(tmp_path / "b.png").convert("RGB"))
    assert _has(img, GAIN) > 20               # the cheeses eaten, marked
    assert _has(img, DEATH) == 0
    # the path runs from blue to orange: both ends of the time scale are on it
    r, g, b = (img[..., k].astype(int) for k in range(3))
    assert ((b > 180) & (r < 90)).sum() > 20 and ((r > 230) & (g > 120) & (g < 180) & (b < 60)).sum() > 20


def test_a_still_picture_up_to_a_frame_stops_there(tmp_path):
    game = load_game("Chase")
    info = record(game, game.compile(game.spec.policies["reference"]), 2, tmp_path / "c.png", frame=90)
    assert info["frames"] == 90
    img = np.asarray(Image.open(tmp_path / "c.png").convert("RGB"))
    assert _has(img, DEATH) == 0 and _has(img, START) > 5
