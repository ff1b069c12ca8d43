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


# --- Collision.Move against walls and tiles, written out again from the C# ----------------------

def ref_cell_sweep(p, d, r, c):
    """Collision.SweepCircleAABB for a 1x1 cell centred at c: (t, n) or None."""
    lo = (c[0] - 0.5 - r, c[1] - 0.5 - r)
    hi = (c[0] + 0.5 + r, c[1] + 0.5 + r)
    t1, t2 = [0.0, 0.0], [0.0, 0.0]
    for k in (0, 1):
        if abs(d[k]) < 1e-5:
            if p[k] < lo[k] or p[k] > hi[k]:
                return None
            t1[k], t2[k] = -math.inf, math.inf
        else:
            inv = 1.0 / d[k]
            a, b = (lo[k] - p[k]) * inv, (hi[k] - p[k]) * inv
            t1[k], t2[k] = min(a, b), max(a, b)
    enter, leave = max(t1), min(t2)
    if enter > leave or leave < 0.0 or enter > 1.0:
        return None
    t = max(enter, 0.0)
    if abs(t1[0] - t1[1]) < 1e-5:                     # a corner: from the closest point of the cell
        q = (p[0] + d[0] * t, p[1] + d[1] * t)
        k = (min(max(q[0], c[0] - 0.5), c[0] + 0.5), min(max(q[1], c[1] - 0.5), c[1] + 0.5))
        v = (q[0] - k[0], q[1] - k[1])
        m = math.sqrt(v[0] * v[0] + v[1] * v[1])
        n = (v[0] / m, v[1] / m)
    elif t1[0] > t1[1]:
        n = (-1.0, 0.0) if d[0] > 0.0 else (1.0, 0.0)
    else:
        n = (0.0, -1.0) if d[1] > 0.0 else (0.0, 1.0)
    return t, n


def ref_move(solid, p, d, r):
    """Collision.Move of a disc of radius r by d in an arena the size of `solid`
    (row i: y in [i - H/2, i + 1 - H/2]), against its bounds and every solid
    cell (QueryEarliest: walls x then y, then cells row by row; the earliest
    hit, normals of hits within 1e-4 of it summed), 8 iterations, 1e-3
    push-off, slide, the leftover clamp and the final clamp."""
    H, W = solid.shape
    half = (W / 2.0, H / 2.0)
    lo = (-half[0] + r, -half[1] + r)
    hi = (half[0] - r, half[1] - r)
    p, todo = list(p), list(d)
    for _ in range(8):
        if todo[0] * todo[0] + todo[1] * todo[1] <= 1e-5 * 1e-5:
            break
        hits = []
        for k in (0, 1):
            if abs(todo[k]) > 1e-5:
                t = ((-half[k] + r - p[k]) if todo[k] < 0.0 else (half[k] - r - p[k])) / todo[k]
                if 0.0 <= t <= 1.0:
                    n = [0.0, 0.0]
                    n[k] = 1.0 if todo[k] < 0.0 else -1.0
                    hits.append((t, tuple(n)))
        for i, j in zip(*np.nonzero(solid)):
            h = ref_cell_sweep(p, todo, r, (-half[0] + (j + 0.5), -half[1] + (i + 0.5)))
            if h is not None:
                hits.append(h)
        best = min([1.0] + [h[0] for h in hits])
        if not hits or best > 1.0 - 1e-5:
            p = [p[0] + todo[0], p[1] + todo[1]]
            break
        m = [0.0, 0.0]
        for t, n in hits:
            if abs(t - best) <= 1e-4:
                m = [m[0] + n[0], m[1] + n[1]]
        if m[0] * m[0] + m[1] * m[1] < 1e-5 * 1e-5:
            m = [-todo[0], -todo[1]]
        ln = math.sqrt(m[0] * m[0] + m[1] * m[1])
        n = (m[0] / ln, m[1] / ln)
        if best > 1e-5:
            p = [p[0] + todo[0] * best, p[1] + todo[1] * best]
            todo = [todo[0] * (1.0 - best), todo[1] * (1.0 - best)]
        p = [p[0] + n[0] * 1e-3, p[1] + n[1] * 1e-3]
        vn = todo[0] * n[0] + todo[1] * n[1]
        if vn < 0.0:
            todo = [todo[0] - n[0] * vn, todo[1] - n[1] * vn]
        if todo[0] * todo[0] + todo[1] * todo[1] > 1e-5 * 1e-5:
            for k in (0, 1):
                g = p[k] + todo[k]
                if g < lo[k]:
                    todo[k] = lo[k] - p[k]
                elif g > hi[k]:
                    todo[k] = hi[k] - p[k]
    return (min(max(p[0], lo[0]), hi[0]), min(max(p[1], lo[1]), hi[1]))


def engine_move(w, p, d, r):
    return mv.move(p[0], p[1], d[0], d[1], r, w.width / 2, w.height / 2, (), w.move_hits)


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


def test_move_hits_are_the_per_cell_sweeps_in_the_originals_order():
    rs = np.random.default_rng(11)
    solid = rs.random((10, 10)) < 0.3
    w = World(solid, 10, 10)
    met = 0
    for _ in range(2000):
        r = float(rs.choice([0.15, 0.25, 0.4]))
        px, py = rs.uniform(-4.7, 4.7, size=2)
        a = rs.uniform(0, 2 * math.pi)
        L = rs.uniform(0.01, 0.3)
        dx, dy = L * math.cos(a), L * math.sin(a)
        want = [ref_cell_sweep((px, py), (dx, dy), r, (j + 0.5 - 5, i + 0.5 - 5))
                for i, j in zip(*np.nonzero(solid))]          # rows up, then columns right
        want = [(h[0], *h[1]) for h in want if h is not None]
        assert list(w.move_hits(px, py, dx, dy, r)) == want
        met += bool(want)
    assert met > 300
    w.close()


def _l_corner():
    """An L of three tiles around the concave corner (1, 1): x in [1, 2] for
    y in [0, 2], and x in [0, 1] for y in [1, 2]."""
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 5] = solid[5, 5] = solid[5, 4] = True
    return solid


def test_move_into_a_concave_corner_merges_the_normals():
    solid = _l_corner()
    w = World(solid, 8, 8)
    r = 0.25                          # the grown faces: x = 0.75 and y = 0.75
    # diagonally into the corner: three cells hit at t = 0.5 (two faces and the
    # corner cell's corner): one diagonal normal, the motion left is all into it
    got = engine_move(w, (0.7, 0.7), (0.1, 0.1), r)
    assert got == pytest.approx((0.75 - 1e-3 / math.sqrt(2),) * 2, abs=1e-15)
    assert got == ref_move(solid, (0.7, 0.7), (0.1, 0.1), r)
    # the y face 5e-5 of the move later: within 1e-4, merged (normal (-1, -2) / sqrt 5)
    hits = w.move_hits(0.7, 0.699995, 0.1, 0.1, r)
    assert [(round(t, 9), nx, ny) for t, nx, ny in hits] == [(0.5, -1.0, 0.0), (0.50005, 0.0, -1.0),
                                                             (0.50005, 0.0, -1.0)]
    got = engine_move(w, (0.7, 0.699995), (0.1, 0.1), r)
    assert got == ref_move(solid, (0.7, 0.699995), (0.1, 0.1), r)
    # the merged normal's slide, (0.02, -0.01), carries it down the x face (one face's
    # normal, then the other's, would stop it at (0.749, 0.749))
    assert got == pytest.approx((0.749, 0.7391005728), abs=1e-9)
    w.close()


def test_move_at_a_convex_corner_takes_the_diagonal_normal():
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 5] = True                # x in [1, 2], y in [0, 1]; grown by 0.25: corner (0.75, -0.25)
    w = World(solid, 8, 8)
    (h,) = w.move_hits(0.65, -0.35, 0.2, 0.2, 0.25)
    assert h[0] == pytest.approx(0.5) and (h[1], h[2]) == pytest.approx((-2 ** -0.5, -2 ** -0.5))
    got = engine_move(w, (0.65, -0.35), (0.2, 0.2), 0.25)
    assert got == pytest.approx((0.75 - 1e-3 / math.sqrt(2), -0.25 - 1e-3 / math.sqrt(2)), abs=1e-12)
    assert got == ref_move(solid, (0.65, -0.35), (0.2, 0.2), 0.25)
    w.close()


def _grazing_starts(rs, solid, n):
    """Starts on or near a grown tile's face or corner (outside, on it, or just
    inside), each with a radius, a step and a direction near the face's
    tangent or into the corner."""
    H, W = solid.shape
    cells = list(zip(*np.nonzero(solid)))
    out = []
    while len(out) < n:
        i, j = cells[rs.integers(len(cells))]
        r = float(rs.choice([0.15, 0.2, 0.25, 0.4]))
        e = 0.5 + r
        cx, cy = j + 0.5 - W / 2, i + 0.5 - H / 2
        off = float(rs.choice([0.0, 1e-7, 1e-5, 1e-4, 1e-3, 2e-3, 1e-2, -1e-6]))
        sx, sy = rs.choice([-1.0, 1.0], size=2)
        if rs.random() < 0.5:             # a corner, aimed into it or along one of its faces
            p = (cx + sx * (e + off), cy + sy * (e + off * rs.random()))
            base = math.atan2(-sy, -sx) if rs.random() < 0.5 else math.atan2(0.0, -sx)
        else:                             # a face, sliding along it (toward a wall end, maybe)
            along = float(rs.uniform(-e - 0.1, e + 0.1))
            if rs.random() < 0.5:
                p = (cx + sx * (e + off), cy + along)
                base = math.atan2(sy, -sx * 0.02)
            else:
                p = (cx + along, cy + sy * (e + off))
                base = math.atan2(-sy * 0.02, sx)
        a = base + float(rs.normal(0.0, 0.3))
        step = 0.04 * float(rs.choice([0.8, 1.0]))
        if -W / 2 + r <= p[0] <= W / 2 - r and -H / 2 + r <= p[1] <= H / 2 - r:
            out.append((p, a, r, step))
    return out


@pytest.mark.parametrize("seed", range(3))
def test_grazing_moves_are_the_originals_bit_for_bit(seed):
    rs = np.random.default_rng(100 + seed)
    solid = rs.random((9, 10)) < 0.3
    solid[4, 2:6] = True              # a wall with two ends
    solid[6, 6:8] = solid[7, 7] = True
    w = World(solid, 10, 9)
    for p, a, r, step in _grazing_starts(rs, solid, 400):
        d = (step * math.cos(a), step * math.sin(a))
        assert engine_move(w, p, d, r) == ref_move(solid, p, d, r), (p, a, r)
    w.close()


@pytest.mark.parametrize("seed", range(2))
def test_sliding_along_walls_frame_by_frame_is_the_originals(seed):
    """Movers turning toward a fixed point beyond a wall, 60 frames each: every
    frame's position the reference's, bit for bit (they slide along faces, past
    wall ends and into corners)."""
    rs = np.random.default_rng(200 + seed)
    solid = _l_corner()
    solid[2, 1:4] = True
    solid[6, 2] = True
    w = World(solid, 8, 8)
    c, s = math.cos(0.05), math.sin(0.05)
    for p, a, r, step in _grazing_starts(rs, solid, 40):
        goal = rs.uniform(-3.5, 3.5, size=2)
        h = (math.cos(a), math.sin(a))
        q = p
        for _ in range(60):
            h = mv.turn_toward(h[0], h[1], goal[0] - p[0], goal[1] - p[1], c, s)
            d = (step * h[0], step * h[1])
            p = engine_move(w, p, d, r)
            q = ref_move(solid, q, d, r)
            assert p == q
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
