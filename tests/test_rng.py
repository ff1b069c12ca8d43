"""The original's generator (RandomHelper.cs `LCG`: PCG32 XSH-RR, stream
0x9E3779B97F4A7C15, seeded as pcg32_srandom) and where its draws go.

The pinned numbers were worked out from the original's algorithm, outside
this code: a few lines of C (uint64 wrap-around, glibc cosf/sinf) running
`LCG(3)` as RandomHelper.cs writes it, and the levels' first picks by hand
from those draws and MJ.Matches' order (symmetry, layer, row, column)."""
import hashlib

import numpy as np
import pytest

from beyond_grid.engine import Game
from beyond_grid.level import BYTE, SOLID, SURFACE, build_grid, build_level
from beyond_grid.registry import load_game_spec
from beyond_grid.rng import PCG32, f32
from beyond_grid.spec import LevelRule

SEED3_UINTS = [430496504, 4256436113, 1632198024, 3928938118]


def test_seeding_and_the_first_draws_of_seed_3():
    g = PCG32(3)
    assert (g.state, g.inc) == (0xCF81A96DC0A96A41, 0x3C6EF372FE94F82B)
    assert [g.next_uint() for _ in range(4)] == SEED3_UINTS
    assert PCG32(52).next_uint() == 2783615896


def test_bounded_next_and_its_rejection_threshold():
    g = PCG32(3)
    assert [g.next_int(10) for _ in range(6)] == [4, 3, 4, 8, 7, 3]
    # n = 3 * 2^30: the threshold (2^32 - n) % n = 2^30 rejects the first draw (430496504)
    g = PCG32(3)
    assert [g.next_int(3 << 30) for _ in range(2)] == [4256436113 % (3 << 30), 1632198024]
    with pytest.raises(ValueError):
        g.next_int(0)


def test_single_bool_uniform_direction():
    g = PCG32(3)
    assert g.next_single() == (SEED3_UINTS[0] >> 8) / 2 ** 24 == 0.10023272037506104
    assert g.next_single() == 0.9910287261009216
    g = PCG32(3)
    assert [g.next_bool() for _ in range(3)] == [True, False, True]     # low bit 0
    assert PCG32(3).uniform(0.0, 600.0) == 60.13963317871094           # float32, as (uniform 0 600)
    assert PCG32(3).direction() == (0.8081566691398621, 0.5889676213264465)   # cosf, sinf
    assert PCG32(3).pick(7) == int(f32(7 * 0.10023272037506104)) == 0


def test_copy_and_state_round_trip():
    g = PCG32(11)
    g.next_uint()
    h = g.copy()
    assert [g.next_uint() for _ in range(5)] == [h.next_uint() for _ in range(5)]
    k = PCG32.from_state(*g.get_state())
    assert k == g and k.next_uint() == g.next_uint()


# --- levels: the first picks, worked out by hand --------------------------------------

def test_first_wall_segment_of_seed_3():
    # (apply "AAAA/AAAA" "AAAA/WWWW") on an empty 12x12: 4 distinct symmetries (the mirror of
    # the rule is itself) of 99 matches each, all in the solid layer; Next(396) of seed 3 is
    # 430496504 % 396 = 152 = 1 * 99 + 53: the second symmetry (the quarter turn, 2 wide and 4
    # tall, its wall in the right column), match 53 = row 4 * 11 + column 9.
    g = build_grid(12, 12, [LevelRule("apply", (("AAAA/AAAA", "AAAA/WWWW"),))], 3)
    walls = np.argwhere(g[SOLID] == BYTE["W"])
    assert walls.tolist() == [[4, 10], [5, 10], [6, 10], [7, 10]]


def test_mousecats_checkerboard_parity_of_seed_3():
    # (apply "GG/GG" "EG/GE"): 2 distinct symmetries (EG/GE, its mirror GE/EG) of 64 matches
    # in the surface layer; Next(128) = 430496504 % 128 = 120: the mirror at row 7, column 0,
    # so E at (7, 1) and (8, 0): the markov fill keeps that parity, E where i + j is even.
    lv = build_level(load_game_spec("MouseCats"), 3)
    i, j = np.indices(lv.surface.shape)
    assert ((lv.surface == "E") == ((i + j) % 2 == 0)).all()
    assert (lv.voxels[SURFACE] != BYTE["G"]).sum() == 41


def test_vacuum_level_and_start_of_seed_3():
    # the whole level and the robot's start (a regression pin: the parts are the ones above)
    g = Game(load_game_spec("Vacuum"))
    text = g.level(3).text()
    assert text.splitlines()[2] == "GGGGGGG#G##G"
    assert [row[10] for row in text.splitlines()[4:8]] == ["#"] * 4      # the first segment stayed
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == "6b58000bcb34688c"
    st = g.initial_state(3)
    assert st.n == 1
    assert (st.x[0], st.y[0]) == (f32(-0.74640429), f32(-0.29525891))


# --- the state carries the generator ---------------------------------------------------

def test_state_copy_carries_the_generator():
    g = Game(load_game_spec("MouseCats"))
    ep = g.episode(3)
    ep.run(stop=40)
    s = ep.state.copy()
    assert s.rng == ep.state.rng and s.rng is not ep.state.rng
    a = ep.run(stop=200)
    b = g.episode(3, state=s).run(stop=200)
    assert a == b and ep.state.same_as(s)
    assert not g.initial_state(3).same_as(s)


def test_initial_state_draws_after_the_level():
    # one generator for the level rules and the setup lines: the initial state's generator
    # is the level's, moved on by the setup's draws
    g = Game(load_game_spec("Vacuum"))
    lv = g.level(3)
    gen = lv.generator()
    st = g.initial_state(3)
    assert gen != st.rng
    for _ in range(60):
        if gen == st.rng:
            break
        gen.next_uint()
    assert gen == st.rng


@pytest.mark.slow
def test_vacuum_original_policy_scores_the_papers_min():
    g = Game(load_game_spec("Vacuum"))
    r = g.evaluate()
    assert r["min"] == 50.0            # the paper's cell: the game file's own policy, 50 seeds
