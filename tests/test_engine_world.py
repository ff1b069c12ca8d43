"""Swept discs against the arena and the solid tiles (pybullet rays against
the inflated tiles), checked against hand-computed distances and against a
direct per-cell implementation of the original's rules."""
from __future__ import annotations

import math
import multiprocessing as mp

import numpy as np
import pytest

from beyond_grid import movement as mv
from beyond_grid.world import MAXT, World, union_edges


def cell_ray(px, py, ux, uy, r, cx, cy):
    """Graphics.SweepCircle for a 1x1 cell, written out again: the entry
    distance of the cell's box grown by r, -1 if missed or left within 0.1."""
    lo_x, hi_x, lo_y, hi_y = cx - 0.5 - r, cx + 0.5 + r, cy - 0.5 - r, cy + 0.5 + r
    if abs(ux) < 1e-4:
        if not lo_x <= px <= hi_x:
            return -1.0
        t1x, t2x = -math.inf, math.inf
    else:
        t1x, t2x = sorted(((lo_x - px) / ux, (hi_x - px) / ux))
    if abs(uy) < 1e-4:
        if not lo_y <= py <= hi_y:
            return -1.0
        t1y, t2y = -math.inf, math.inf
    else:
        t1y, t2y = sorted(((lo_y - py) / uy, (hi_y - py) / uy))
    enter, leave = max(t1x, t1y), min(t2x, t2y)
    if enter > leave or leave <= 0.1:
        return -1.0
    return max(enter, 0.0)


def reference(solid, px, py, ux, uy, r):
    H, W = solid.shape
    best = MAXT
    for i, j in zip(*np.nonzero(solid)):
        t = cell_ray(px, py, ux, uy, r, j + 0.5 - W / 2, i + 0.5 - H / 2)
        if 0.0 <= t < best:
            best = t
    return best


def test_union_of_one_inflated_cell_is_a_square():
    solid = np.zeros((3, 3), dtype=bool)
    solid[1, 1] = True
    edges = union_edges(solid, 0.25)
    assert len(edges) == 4
    xs = sorted({e[0] for e in edges} | {e[2] for e in edges})
    assert xs == [0.75, 2.25]


def test_merged_walls_have_no_inner_edges():
    solid = np.zeros((4, 6), dtype=bool)
    solid[1, 1:5] = True
    edges = union_edges(solid, 0.2)
    assert len(edges) == 4            # one rectangle 4 + 0.4 by 1 + 0.4


def test_bounds_hit():
    # radius 0.2 in a 8x8 arena: the centre can go to 3.8
    assert mv.bound_hit(0.0, 0.0, 1.0, 0.0, 0.2, 4.0, 4.0) == pytest.approx(3.8)
    u = (math.cos(0.3), math.sin(0.3))
    assert mv.bound_hit(1.0, 0.5, *u, 0.2, 4.0, 4.0) == pytest.approx(min(2.8 / u[0], 3.3 / u[1]))
    assert mv.bound_hit(3.9, 0.0, -1.0, 0.0, 0.2, 4.0, 4.0) == 0.0      # outside the shrunk bounds


def test_sweep_against_a_solid_tile_hand_computed():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 6] = True                 # x in [2, 3], y in [0, 1]
    w = World(solid, 8, 8, radii=(0.2,))
    # straight at its left face: the face grown by r is at x = 1.8
    assert w.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8) == pytest.approx(1.8, abs=1e-12)
    # passing just above the grown box: no hit
    assert w.sweep(0.0, 1.21, 1.0, 0.0, 0.2, 3.8) == MAXT
    # at 45 degrees to the square (not rounded) corner of the grown box at (1.8, -0.2)
    u = 1 / math.sqrt(2)
    d = w.sweep(0.8, -1.2, u, u, 0.2, 10.0)
    assert d == pytest.approx(math.sqrt(2), abs=1e-12)
    w.close()


def test_the_01_rule():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 6] = True                 # x in [2, 3], y in [0, 1]; grown by 0.2: [1.8, 3.2] x [-0.2, 1.2]
    w = World(solid, 8, 8)
    r = 0.2
    # a disc overlapping the cell, heading out: it leaves the grown box within 0.05 -> ignored
    assert w.sweep(1.85, 0.5, -1.0, 0.0, r, 5.0) == MAXT
    # deeper inside, leaving only after 0.3: stopped at once
    assert w.sweep(2.1, 0.5, -1.0, 0.0, r, 5.0) == 0.0
    # grazing the corner: in at y = -0.2 + ..., out within 0.1 -> ignored
    a = math.radians(10)
    px, py = 1.8 - 0.03 * math.cos(a), 1.2 - 0.03 * math.sin(a) - 0.005
    assert reference(solid, px, py, math.cos(a), math.sin(a), r) == MAXT
    assert w.sweep(px, py, math.cos(a), math.sin(a), r, 5.0) == MAXT
    w.close()


@pytest.mark.parametrize("seed", range(6))
def test_sweeps_match_the_per_cell_rule(seed):
    rs = np.random.default_rng(seed)
    H, W = 10, 12
    solid = rs.random((H, W)) < 0.25
    w = World(solid, W, H)
    for _ in range(300):
        r = float(rs.choice([0.15, 0.2, 0.25, 0.4, 0.5]))
        px = float(rs.uniform(-W / 2 + r, W / 2 - r))
        py = float(rs.uniform(-H / 2 + r, H / 2 - r))
        a = float(rs.uniform(0, 2 * math.pi))
        ux, uy = math.cos(a), math.sin(a)
        if min(abs(ux), abs(uy)) < 1e-3:
            continue                   # the original zeroes components below 1e-4
        bound = mv.bound_hit(px, py, ux, uy, r, W / 2, H / 2)
        want = min(bound, reference(solid, px, py, ux, uy, r))
        got = min(bound, w.sweep(px, py, ux, uy, r, bound))
        assert got == pytest.approx(want, abs=1e-9), (px, py, a, r)
    w.close()


def test_batched_sweeps_equal_single_ones():
    rs = np.random.default_rng(7)
    solid = rs.random((9, 9)) < 0.3
    w = World(solid, 9, 9)
    for _ in range(40):
        px, py = rs.uniform(-4, 4, size=2)
        a = rs.uniform(0, 2 * math.pi, size=32)
        ux, uy = np.cos(a), np.sin(a)
        lim = np.array([mv.bound_hit(px, py, x, y, 0.25, 4.5, 4.5) for x, y in zip(ux, uy)])
        many = w.sweep_many(float(px), float(py), ux, uy, 0.25, lim)
        one = [w.sweep(float(px), float(py), float(x), float(y), 0.25, float(l)) for x, y, l in zip(ux, uy, lim)]
        assert many == pytest.approx(np.array(one), abs=1e-12)
    w.close()


def test_move_hits_match_the_per_cell_sweep():
    rs = np.random.default_rng(11)
    solid = rs.random((10, 10)) < 0.3
    w = World(solid, 10, 10)
    checked = 0
    for _ in range(2000):
        r = 0.25
        px, py = rs.uniform(-4.7, 4.7, size=2)
        if w.inside(px, py, r):
            continue
        a = rs.uniform(0, 2 * math.pi)
        L = rs.uniform(0.01, 0.3)
        dx, dy = L * math.cos(a), L * math.sin(a)
        hits = w.move_hits(px, py, dx, dy, r)
        want = [mv.sweep_circle_aabb(px, py, dx, dy, r, j + 0.5 - 5, i + 0.5 - 5, 0.5, 0.5)
                for i, j in zip(*np.nonzero(solid))]
        want = [h for h in want if h is not None]
        if not want:
            assert not hits
            continue
        best = min(h[0] for h in want)
        assert hits and min(h[0] for h in hits) == pytest.approx(best, abs=1e-9)
        n = [h for h in want if abs(h[0] - best) < 1e-12][0]
        if abs(abs(n[1]) - 1) < 1e-12 or abs(abs(n[2]) - 1) < 1e-12:   # not an exact corner
            assert (hits[0][1], hits[0][2]) == pytest.approx((n[1], n[2]), abs=1e-9)
        checked += 1
    assert checked > 50
    w.close()


def _child_sweep(q, w):
    q.put(w.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8))


def test_world_reconnects_after_fork():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 6] = True
    w = World(solid, 8, 8)
    assert w.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8) == pytest.approx(1.8)   # connected in the parent
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_child_sweep, args=(q, w))
    p.start()
    p.join(60)
    assert p.exitcode == 0
    assert q.get(timeout=5) == pytest.approx(1.8)
    w.close()


def test_levels_share_one_client_but_not_their_walls():
    a = np.zeros((8, 8), dtype=bool)
    a[4, 6] = True                     # a wall at x in [2, 3]
    b = np.zeros((8, 8), dtype=bool)
    b[4, 5] = True                     # a wall at x in [1, 2]
    wa, wb = World(a, 8, 8), World(b, 8, 8)
    assert wa.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8) == pytest.approx(1.8)
    assert wb.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8) == pytest.approx(0.8)
    assert wa._client == wb._client
    wb.close()
    assert wa.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8) == pytest.approx(1.8)
    assert wb.sweep(0.0, 0.5, 1.0, 0.0, 0.2, 3.8) == pytest.approx(0.8)   # rebuilt on use
    wa.close()
    wb.close()
