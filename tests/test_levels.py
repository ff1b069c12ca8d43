"""Levels: the rewrite-rule interpreter (apply, markov, for, par with the
square symmetries, as the original's MJ.cs) and the 14 games' levels: every
open region connected, the wall segments the rules ask for, the floor
decoration, a pure function of the seed."""
import numpy as np
import pytest

from beyond_grid import rng
from beyond_grid.level import (
    BYTE,
    SOLID,
    SURFACE,
    Level,
    LevelRuleError,
    apply_rule,
    build_grid,
    build_level,
    check_rule,
    empty_grid,
    random_position,
    random_tile,
    run_rules,
    symmetries,
)
from beyond_grid.registry import game_names, load_game_spec
from beyond_grid.spec import LevelRule
from tests.levels import diagonal_only_contacts, is_checkerboard, regions

GAMES = game_names()
WALLED = ["Hide", "Lawnmower", "Pathfinding", "Seek", "Vacuum"]
DECORATED = ["ButtonCheeseCats", "MouseCats"]


@pytest.fixture(scope="module")
def specs():
    return {n: load_game_spec(n) for n in GAMES}


def grid_of(text_rows: list[str]) -> np.ndarray:
    """A grid whose solid layer is the rows (row 0 first); surface grass."""
    h, w = len(text_rows), len(text_rows[0])
    g = empty_grid(w, h)
    for i, row in enumerate(text_rows):
        g[SOLID, i] = [BYTE[c] for c in row]
    return g


def solid_text(g: np.ndarray) -> list[str]:
    return ["".join("AEGWS"[v] for v in row) for row in g[SOLID]]


# --- the interpreter ------------------------------------------------------------

def test_symmetries_are_the_distinct_images_of_the_rule():
    assert len(symmetries("AAAA/AAAA", "AAAA/WWWW")) == 4     # wall on either long side, 2 orientations
    assert len(symmetries("A", "S")) == 1
    assert len(symmetries("WWW", "WAW")) == 2                # horizontal and vertical
    assert len(symmetries("EA", "EE")) == 4                  # the 4 flood directions
    assert len(symmetries("AW/WA", "AA/WA")) == 4
    assert len(symmetries("EG/GG", "EG/GE")) == 4            # the 4 diagonals


def test_rule_shapes_and_codes_are_checked():
    for bad in [("AA", "A"), ("AA/A", "AA/AA"), ("AX", "AA"), ("", "")]:
        with pytest.raises(LevelRuleError):
            check_rule(*bad)


def test_apply_rewrites_one_random_match_or_reports_none():
    g = grid_of(["AAA", "AWA", "AAA"])
    d = rng.PCG32(1)
    assert not apply_rule(g, "WW", "AA", d)              # no two walls in a row
    assert apply_rule(g, "W", "S", d)
    assert solid_text(g) == ["AAA", "ASA", "AAA"]
    picks = set()
    for seed in range(40):                               # every match can be drawn
        g = grid_of(["AAA", "AAA"])
        apply_rule(g, "A", "W", rng.PCG32(seed))
        picks.add(tuple(np.argwhere(g[SOLID] == BYTE["W"])[0]))
    assert len(picks) == 6


def test_apply_uses_the_rotations_too():
    g = grid_of(["A", "A", "A", "A"])                    # only a vertical run fits
    assert apply_rule(g, "AAAA", "WWWW", rng.PCG32(0))
    assert solid_text(g) == ["W", "W", "W", "W"]


def test_patterns_match_the_layer_that_holds_their_codes():
    g = empty_grid(4, 4)                                 # surface all G, solid all A, buried all E
    d = rng.PCG32(2)
    assert apply_rule(g, "GG/GG", "EG/GE", d)            # grass: the surface
    assert (g[SOLID] == BYTE["A"]).all() and (g[SURFACE] == BYTE["E"]).sum() == 2
    assert apply_rule(g, "AA", "WW", d)                  # air: the solid layer
    assert (g[SOLID] == BYTE["W"]).sum() == 2
    assert (g[0] == BYTE["E"]).all()                     # the buried layer is never matched


def test_markov_restarts_from_its_first_rule():
    # two rooms split by a single wall: the flood (EA) fills the first room, then one
    # wall breaks (EWA), then the flood goes on into the second room
    g = grid_of(["EAAWAA",
                 "AAAWAA"])
    run_rules(g, [LevelRule("markov", (("EA", "EE"), ("EWA", "EEE")))], rng.PCG32(5))
    rows = solid_text(g)
    assert "".join(rows).count("A") == 0
    assert "".join(rows).count("W") == 1                  # exactly one wall broken


def test_for_repeats_and_par_rewrites_every_cell():
    g = empty_grid(8, 8)
    run_rules(g, [LevelRule("for", count=3, body=(LevelRule("apply", (("A", "W"),)),))],
              rng.PCG32(0))
    assert (g[SOLID] == BYTE["W"]).sum() == 3
    run_rules(g, [LevelRule("par", (("W", "S"),)), LevelRule("par", (("G", "E"),))], rng.PCG32(0))
    assert (g[SOLID] == BYTE["S"]).sum() == 3 and (g[SURFACE] == BYTE["E"]).all()


def test_unreached_pockets_become_solid():
    # a pocket behind a double wall cannot be joined: par A S fills it, par E A opens the rest
    g = grid_of(["AAAAWWA",
                 "AAAAWWA",
                 "AAAAWWA"])
    rules = [LevelRule("apply", (("AA/AA", "EE/EE"),)),
             LevelRule("markov", (("EA", "EE"), ("EWA", "EEE"))),
             LevelRule("par", (("A", "S"),)), LevelRule("par", (("E", "A"),))]
    # the seed 2x2 of earth must land in the big room: pin it there
    g[SOLID, 0:2, 0:2] = BYTE["E"]
    run_rules(g, rules[1:], rng.PCG32(0))
    assert solid_text(g) == ["AAAAWWS"] * 3


# --- the games' levels ---------------------------------------------------------------

def test_levels_are_a_function_of_the_seed(specs):
    for name in WALLED:
        spec = specs[name]
        a, b, c = build_level(spec, 3), build_level(spec, 3), build_level(spec, 4)
        assert np.array_equal(a.voxels, b.voxels), name
        assert not np.array_equal(a.voxels, c.voxels), name
    for name in DECORATED:          # a checkerboard of either colour: both show up over the seeds
        spec = specs[name]
        boards = {build_level(spec, s).surface.tobytes() for s in range(3, 23)}
        assert len(boards) == 2, name


@pytest.mark.parametrize("name", WALLED)
def test_every_open_region_is_connected(specs, name):
    spec = specs[name]
    for seed in spec.seeds:
        lv = build_level(spec, seed)
        assert lv.solid.shape == (int(spec.height), int(spec.width))
        parts = regions(lv.free)
        assert len(parts) == 1, (name, seed, len(parts))
        assert lv.free.sum() > 0.6 * lv.free.size, (name, seed)
        assert set(np.unique(lv.voxels[SOLID])) <= {BYTE["A"], BYTE["W"], BYTE["S"]}
        assert (lv.surface == "G").all()                   # nothing decorates these floors


@pytest.mark.parametrize("name,segments,length,holes",
                         [("Lawnmower", 7, 4, 4), ("Vacuum", 7, 4, 4), ("Seek", 18, 4, 7),
                          ("Hide", 12, 5, 5), ("Pathfinding", 12, 4, 0)])
def test_wall_segments_as_the_rules_ask(specs, name, segments, length, holes):
    spec = specs[name]
    n_seg = 1 + (holes > 0)                # the for-segments rule, then the for-holes rule
    for seed in spec.seeds[:20]:
        g = build_grid(int(spec.width), int(spec.height), spec.level[:1], seed)
        walls = g[SOLID] == BYTE["W"]
        assert walls.sum() == segments * length, (name, seed)
        g = build_grid(int(spec.width), int(spec.height), spec.level[:n_seg + 1], seed)
        walls = g[SOLID] == BYTE["W"]
        # the holes, then the diagonal clean-up (which only removes walls)
        assert walls.sum() <= segments * length - holes, (name, seed)
        assert walls.sum() >= segments * length - holes - segments * length // 3, (name, seed)
        assert diagonal_only_contacts(walls) == 0, (name, seed)
        lv = build_level(spec, seed)
        assert lv.solid.sum() >= walls.sum() - 2 * segments, (name, seed)   # few walls broken
        assert lv.solid.sum() <= 0.4 * lv.solid.size, (name, seed)


@pytest.mark.parametrize("name", DECORATED)
def test_floor_decoration_is_a_checkerboard(specs, name):
    spec = specs[name]
    for seed in spec.seeds:
        lv = build_level(spec, seed)
        assert not lv.solid.any()
        assert is_checkerboard(lv.surface == "E"), (name, seed)
        assert set(np.unique(lv.surface)) == {"E", "G"}


def test_games_without_rules_are_open_grass(specs):
    for name in GAMES:
        spec = specs[name]
        if spec.level:
            continue
        lv = build_level(spec, spec.seeds[0])
        assert lv.solid.shape == (int(spec.height), int(spec.width))
        assert not lv.solid.any() and (lv.surface == "G").all(), name


def test_tile_geometry():
    lv = Level(width=4, height=2, seed=0, voxels=empty_grid(4, 2))
    assert lv.center(0, 0) == (-1.5, -0.5)
    assert lv.tile_of(-1.5, -0.5) == (0, 0) and lv.tile_of(1.99, 0.99) == (1, 3)
    assert len(lv.free_tiles) == 8


# --- placement -------------------------------------------------------------------------

def test_random_tile_avoids_solid_and_occupied_tiles():
    g = grid_of(["WWWW", "WAAW", "WWWW"])
    solid = g[SOLID] != 0
    for seed in range(30):
        f = random_tile(solid, [5], rng.PCG32(seed))
        assert f == 6                                   # the one free, empty tile
    assert random_tile(solid, [5, 6], rng.PCG32(0)) is None
    open_ = np.zeros((4, 4), dtype=bool)
    seen = {random_tile(open_, [0], rng.PCG32(s)) for s in range(200)}
    assert seen == set(range(1, 16))


def test_random_position_stays_inside_the_tile():
    lv = Level(width=6, height=6, seed=0, voxels=empty_grid(6, 6))
    for seed in range(30):
        x, y = random_position(lv, [], (0.4, 0.4), rng.PCG32(seed))
        i, j = lv.tile_of(x, y)
        cx, cy = lv.center(i, j)
        assert abs(x - cx) <= 0.3 + 1e-9 and abs(y - cy) <= 0.3 + 1e-9
    x, y = random_position(lv, [], (4.0, 0.4), rng.PCG32(1))   # wider than a tile: centred
    assert x == lv.center(*lv.tile_of(x, y))[0]
