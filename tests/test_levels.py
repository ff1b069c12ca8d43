"""Every evaluation seed of every game gives a winnable level: from where the
character under test starts, every object's start, every place things can
spawn, and every tile can be reached (an independent search, not the
generator's own)."""
import numpy as np
import pytest

from beyond_grid.level import Level
from beyond_grid.registry import game_names, load_game_spec
from tests.levels import can_reach, can_reach_box, reachable_from

GAMES = game_names()


@pytest.mark.parametrize("name", GAMES)
def test_every_evaluation_seed_is_winnable(name):
    spec = load_game_spec(name)
    me = spec.policy_object
    touch = me.footprint + 0.1
    for seed in range(1, spec.seeds + 1):
        lv = Level(spec, seed)
        start = lv.placements[me.name][0]
        xs, ys, seen = reachable_from(lv, start.x, start.y, me.footprint)
        assert seen.sum() > 0, (name, seed)
        for obj in spec.objects:
            for pl in lv.placements[obj.name]:
                assert can_reach(xs, ys, seen, pl.x, pl.y, obj.footprint + touch), (name, seed, obj.name, pl)
        rng = np.random.default_rng(seed)
        for obj in spec.objects:                 # where things may appear later
            if obj.spawn.mode == "at":           # fixed points: checked above
                continue
            for _ in range(20):
                xy = lv.sample_point(rng, obj.footprint, obj.spawn, [], {})
                assert xy is not None, (name, seed, obj.name)
                assert can_reach(xs, ys, seen, *xy, obj.footprint + touch), (name, seed, obj.name, xy)
        if lv.tile_set is not None:
            cell = spec.tiles.cell
            ox, oy = lv.tile_origin
            for i, j in zip(*np.nonzero(lv.tile_set)):   # a centre can pass over every set tile
                assert can_reach_box(xs, ys, seen, ox + i * cell, oy + j * cell, ox + (i + 1) * cell,
                                     oy + (j + 1) * cell), (name, seed, i, j)


@pytest.mark.parametrize("name", GAMES)
def test_levels_are_a_function_of_the_seed(name):
    spec = load_game_spec(name)
    a, b, c = Level(spec, 3), Level(spec, 3), Level(spec, 4)
    assert a.boxes == b.boxes and a.cylinders == b.cylinders and a.placements == b.placements
    assert (a.boxes, a.placements) != (c.boxes, c.placements)
