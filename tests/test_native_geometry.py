"""The native geometry kernels (beyond_grid.native.geometry) against the
reference World, bit for bit, on every level of every game (evaluation
seeds, whatever the levels hold), for every caster radius the game uses:
random rays, rays aimed at the union's vertices and grazing its wall ends
(the band where pybullet's tolerance and its tree disagree), rays from in
and near tiles (the 0.1 rule), maxDirection's 32-ray batches, and moves
(grazing ones included), with and without obstacles. Also the tables against
pybullet's own rays."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from beyond_grid import movement as mv
from beyond_grid.engines import load_game
from beyond_grid.level import build_level
from beyond_grid.native import geometry as G
from beyond_grid.world import World, exact_fractions, pybullet

GAMES = sorted(f[:-5] for f in os.listdir(os.path.join(os.path.dirname(__file__), "..", "game_specs"))
               if f.endswith(".yaml"))


def bits(a) -> bytes:
    return np.asarray(a, dtype=np.float64).tobytes()


def same(a, b) -> bool:
    """Equal as float64 bit patterns (signed zeros apart, NaNs alike)."""
    return bits(a) == bits(b)


@cache
def game(name):
    return load_game(name)


def levels(name, seeds=None):
    g = game(name)
    for seed in (g.spec.seeds if seeds is None else seeds):
        lv = build_level(g.spec, seed)
        solid = np.asarray(lv.solid, dtype=bool)
        yield seed, World(solid, g.width, g.height, g.radii), G.NativeWorld(solid, g.width, g.height, g.radii)


def bound_limits(px, py, ux, uy, r, w):
    """The engine's limit for a batch: the distance to the arena's bounds shrunk by r."""
    lo_x, hi_x = -w.width / 2 + r, w.width / 2 - r
    lo_y, hi_y = -w.height / 2 + r, w.height / 2 - r
    tx = np.full(len(ux), G.MAXT)
    np.divide(np.where(ux > 0.0, hi_x - px, lo_x - px), ux, out=tx, where=ux != 0.0)
    ty = np.full(len(uy), G.MAXT)
    np.divide(np.where(uy > 0.0, hi_y - py, lo_y - py), uy, out=ty, where=uy != 0.0)
    return np.minimum(tx, ty)


def origins(rs, w, r, n):
    """Random points of the arena shrunk by r: half anywhere, half near solid
    tiles (within r + 0.15 of a tile's box: in it, on it, just outside)."""
    out = []
    cells = list(zip(*np.nonzero(w.solid)))
    for k in range(n):
        if k % 2 == 0 or not cells:
            x = rs.uniform(-w.width / 2 + r, w.width / 2 - r)
            y = rs.uniform(-w.height / 2 + r, w.height / 2 - r)
        else:
            i, j = cells[rs.integers(len(cells))]
            e = 0.5 + r + 0.15
            x = j + 0.5 - w.ox + rs.uniform(-e, e)
            y = i + 0.5 - w.oy + rs.uniform(-e, e)
            x = min(max(x, -w.width / 2 + r), w.width / 2 - r)
            y = min(max(y, -w.height / 2 + r), w.height / 2 - r)
        out.append((float(x), float(y)))
    return out


def band_rays(rs, table, vx, vy, r, w, n):
    """Rays that graze the union's vertices: aimed at one from a random point,
    offset sideways by 0 to 2e-3 (the band is at most ~1e-3 wide), and rays
    running along a wall's line, a hair to either side, toward its end."""
    out = []
    if not len(vx):
        return out
    offs = [0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7, -1e-7, 1e-6, -1e-6, 1e-5, -1e-5, 5e-5, -5e-5,
            1e-4, -1e-4, 3e-4, -3e-4, 6e-4, -6e-4, 1e-3, -1e-3, 2e-3, -2e-3]
    for k in range(n):
        if k % 3 < 2:
            v = rs.integers(len(vx))
            x, y = origins(rs, w, r, 1)[0]
            a = math.atan2(vy[v] - y, vx[v] - x)
            L = math.hypot(vx[v] - x, vy[v] - y)
            if L < 1e-9:
                continue
            a += float(offs[rs.integers(len(offs))]) / L
            out.append((x, y, math.cos(a), math.sin(a)))
        else:
            e = table[rs.integers(len(table))]
            kind, c, lo, hi = e[0], e[1], e[2], e[3]
            end = lo if rs.random() < 0.5 else hi
            side = float(offs[rs.integers(len(offs))])
            back = float(rs.uniform(0.05, 3.0)) * (1.0 if end == lo else -1.0)
            tilt = float(offs[rs.integers(len(offs))])
            if kind == 0.0:       # along x = c toward its end at y = end
                x, y = c + side, end - back
                ux, uy = tilt, math.copysign(1.0, back)
            else:
                x, y = end - back, c + side
                ux, uy = math.copysign(1.0, back), tilt
            m = math.hypot(ux, uy)
            x = min(max(x, -w.width / 2 + r), w.width / 2 - r)
            y = min(max(y, -w.height / 2 + r), w.height / 2 - r)
            out.append((x, y, ux / m, uy / m))
    return out


def max_direction_units(hx, hy):
    """maxDirection's 32 directions around the heading (0, +1, -1, ..., +16) x pi/32."""
    ks = [0] + [s * k for k in range(1, 16) for s in (1, -1)] + [16]
    a = math.atan2(hy, hx) + np.array(ks) * (math.pi / 32)
    return np.cos(a), np.sin(a)


def check_rays(w, nw, rs, r, n_random, n_band):
    geo = w._ensure_body(r)
    rays = [(x, y, *(lambda a: (math.cos(a), math.sin(a)))(rs.uniform(0, 2 * math.pi)))
            for x, y in origins(rs, w, r, n_random)]
    rays += band_rays(rs, geo.table, geo.vx, geo.vy, r, w, n_band)
    for x, y, ux, uy in rays:
        for limit in (mv.bound_hit(x, y, ux, uy, r, w.width / 2, w.height / 2), float(rs.uniform(0.0, 0.3))):
            want = w.sweep(x, y, ux, uy, r, limit)
            got = nw.sweep(x, y, ux, uy, r, limit)
            assert same(got, want), (x, y, ux, uy, r, limit, got, want)
    return len(rays) * 2


def check_batches(w, nw, rs, r, n):
    cnt = 0
    geo = w._ensure_body(r)
    starts = origins(rs, w, r, n)
    if len(geo.vx):            # and from near the vertices
        for v in rs.integers(len(geo.vx), size=max(1, n // 4)):
            d = float(rs.choice([0.0, 1e-6, 1e-4, 1e-3, 3e-3, 0.05]))
            starts.append((float(geo.vx[v] + d * rs.choice([-1, 1])), float(geo.vy[v] + d * rs.choice([-1, 1]))))
    for x, y in starts:
        a = rs.uniform(0, 2 * math.pi)
        ux, uy = max_direction_units(math.cos(a), math.sin(a))
        lim = bound_limits(x, y, ux, uy, r, w)
        want = w.sweep_many(x, y, ux, uy, r, lim)
        got = nw.sweep_many(x, y, ux, uy, r, lim)
        assert same(got, want), (x, y, a, r)
        cnt += len(ux)
    return cnt


def grazing_moves(rs, w, r, n):
    """Moves from on or near a grown tile's face or corner, along the face or into the corner."""
    cells = list(zip(*np.nonzero(w.solid)))
    out = []
    for _ in range(n):
        i, j = cells[rs.integers(len(cells))]
        e = 0.5 + r
        cx, cy = j + 0.5 - w.ox, i + 0.5 - w.oy
        off = float(rs.choice([0.0, 1e-7, 1e-5, 1e-4, 1e-3, 2e-3, 1e-2, -1e-6]))
        sx, sy = rs.choice([-1.0, 1.0], size=2)
        if rs.random() < 0.5:
            p = (cx + sx * (e + off), cy + sy * (e + off * rs.random()))
            base = math.atan2(-sy, -sx) if rs.random() < 0.5 else math.atan2(0.0, -sx)
        else:
            along = float(rs.uniform(-e - 0.1, e + 0.1))
            if rs.random() < 0.5:
                p = (cx + sx * (e + off), cy + along)
                base = math.atan2(sy, -sx * 0.02)
            else:
                p = (cx + along, cy + sy * (e + off))
                base = math.atan2(-sy * 0.02, sx)
        a = base + float(rs.normal(0.0, 0.3))
        step = 0.04 * float(rs.choice([0.8, 1.0, 1.5]))
        out.append((float(p[0]), float(p[1]), step * math.cos(a), step * math.sin(a)))
    return out


def check_moves(w, nw, rs, r, n):
    moves = []
    for x, y in origins(rs, w, r, n):
        a = rs.uniform(0, 2 * math.pi)
        L = 0.04 * float(rs.choice([0.8, 1.0, 1.5])) if rs.random() < 0.8 else float(rs.uniform(0.0, 1.0))
        moves.append((x, y, L * math.cos(a), L * math.sin(a)))
    if w.any_solid:
        moves += grazing_moves(rs, w, r, n)
    hw, hh = w.width / 2, w.height / 2
    for k, (x, y, dx, dy) in enumerate(moves):
        want = list(w.move_hits(x, y, dx, dy, r)) if w.any_solid else []
        got = nw.move_hits(x, y, dx, dy, r)
        assert len(got) == len(want) and all(same(g, h) for g, h in zip(got, want)), (x, y, dx, dy, r)
        obstacles = []
        if k % 3 == 0:                   # some objects nearby: circles and cuboids
            for _ in range(int(rs.integers(1, 4))):
                box = bool(rs.random() < 0.5)
                obstacles.append((box, x + float(rs.uniform(-0.8, 0.8)), y + float(rs.uniform(-0.8, 0.8)),
                                  float(rs.uniform(0.1, 0.6)), float(rs.uniform(0.1, 0.6))))
        want_p = mv.move(x, y, dx, dy, r, hw, hh, obstacles, w.move_hits if w.any_solid else None)
        got_p = nw.move(x, y, dx, dy, r, obstacles)
        assert same(got_p, want_p), (x, y, dx, dy, r, obstacles)
        c = (x + dx, y + dy)
        assert same(nw.clearance(*c), w.clearance(*c))
        assert nw.inside(c[0], c[1], r) == w.inside(c[0], c[1], r)
    return len(moves)


def check_level(w, nw, seed, n_random=40, n_band=60, n_batch=6, n_move=40):
    rs = np.random.default_rng(seed)
    cnt = {"rays": 0, "batch_rays": 0, "moves": 0}
    for r in game_radii(w):
        if w.any_solid:
            cnt["rays"] += check_rays(w, nw, rs, r, n_random, n_band)
            cnt["batch_rays"] += check_batches(w, nw, rs, r, n_batch)
        else:
            assert nw.sweep(0.0, 0.0, 1.0, 0.0, r, 3.0) == w.sweep(0.0, 0.0, 1.0, 0.0, r, 3.0)
        cnt["moves"] += check_moves(w, nw, rs, r, n_move)
    return cnt


def game_radii(w):
    return w.radii


@pytest.mark.parametrize("name", GAMES)
def test_native_geometry_is_the_reference_bit_for_bit(name):
    total = {"rays": 0, "batch_rays": 0, "moves": 0}
    for seed, w, nw in levels(name):
        for k, v in check_level(w, nw, seed).items():
            total[k] += v
        w.close()
    assert total["moves"] > 0
    if any(w.any_solid for _, w, _ in levels(name, game(name).spec.seeds[:1])):
        assert total["rays"] > 0 and total["batch_rays"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hide", "seek", "lawnmower", "vacuum", "pathfinding"])
def test_native_geometry_exhaustive(name):
    for seed, w, nw in levels(name):
        check_level(w, nw, seed + 1000, n_random=600, n_band=1500, n_batch=100, n_move=600)
        w.close()


@pytest.mark.parametrize("name", ["hide", "seek", "lawnmower", "vacuum", "pathfinding"])
def test_native_tables_agree_with_pybullets_mesh(name):
    """pybullet's raw rays against the walls: wherever its first hit is a
    wall (not a vertex's marker, i.e. no wall end within the band before it),
    its fraction is the native walk's bit for bit; elsewhere the native walk is
    the exact rule (world.exact_fractions). And pybullet itself disagrees with
    the rule only on marker rays."""
    pb = pybullet()
    n_wall = n_band = 0
    for seed, w, nw in levels(name):
        rs = np.random.default_rng(seed + 7)
        for r in w.radii:
            geo = w._ensure_body(r)
            rad = nw.tables(r)
            n = 400
            fx = rs.uniform(-w.width / 2 + r, w.width / 2 - r, n)
            fy = rs.uniform(-w.height / 2 + r, w.height / 2 - r, n)
            k = rs.integers(len(geo.vx), size=n)
            a = np.where(rs.random(n) < 0.5, rs.uniform(0, 2 * np.pi, n),
                         np.arctan2(geo.vy[k] + rs.normal(0, 5e-4, n) - fy, geo.vx[k] + rs.normal(0, 5e-4, n) - fx))
            L = rs.uniform(0.05, 25.0, n)
            tx, ty = fx + np.cos(a) * L, fy + np.sin(a) * L
            z = np.full(n, geo.z)
            res = pb.rayTestBatch(np.stack([fx, fy, z], 1), np.stack([tx, ty, z], 1), physicsClientId=w._client)
            native = np.array([G.ray_fraction(rad, w.ox, w.oy, *q) for q in zip(fx, fy, tx, ty)])
            rule = exact_fractions(geo.table, fx, fy, tx, ty)
            assert same(native, rule)
            for q, h in enumerate(res):
                if h[0] == geo.marker:
                    n_band += 1
                elif not geo.near_vertex(float(fx[q]), float(fy[q])):
                    assert same(h[2], native[q]), (fx[q], fy[q], tx[q], ty[q], h, native[q])
                    n_wall += 1
        w.close()
    assert n_wall > 1000 and n_band > 10


def test_exact_rule_closes_concave_corners_and_counts_grazed_convex_ones():
    """A ray through a concave vertex of the union hits (no gap between the
    two edges' extents); one passing 1e-6 outside a convex vertex misses it,
    one 1e-10 outside it counts (the rule's 1e-9)."""
    solid = np.zeros((8, 8), dtype=bool)
    solid[4, 5] = solid[5, 5] = solid[5, 4] = True     # an L: concave corner of the grown union at (0.75, 0.75)
    w = World(solid, 8, 8, (0.25,))
    nw = G.NativeWorld(solid, 8, 8, (0.25,))
    u = 1 / math.sqrt(2)
    for x in (0.0, 0.1, 0.3):
        assert same(w.sweep(x, x, u, u, 0.25, 5.0), nw.sweep(x, x, u, u, 0.25, 5.0))
        assert abs(nw.sweep(x, x, u, u, 0.25, 5.0) - (0.75 - x) * math.sqrt(2)) < 1e-12
    # the convex corner (2.25, -0.25) of tile (4, 5) grown: along y = -0.25 - e toward +x
    for e, hit in ((1e-6, False), (1e-10, True)):
        got = nw.sweep(0.5, -0.25 - e, 1.0, 0.0, 0.25, 3.0)
        assert same(got, w.sweep(0.5, -0.25 - e, 1.0, 0.0, 0.25, 3.0))
        assert (got < G.MAXT) == hit
    w.close()


_COLD = """
import re, sys, time
t = time.perf_counter()
from beyond_grid.native import geometry as G
G.ensure_compiled()
took = time.perf_counter() - t
fma = re.compile(r"\\bv?f(n)?m(add|sub)\\d{3}[sp][sd]\\b")
found = sum(len(fma.findall(a)) for k in G.KERNELS for a in k.inspect_asm().values())
from numba import njit
@njit(fastmath=True)
def fused(a, b, c):
    return a * b + c
fused(1.0, 2.0, 3.0)
control = sum(len(fma.findall(a)) for a in fused.inspect_asm().values())
print(took, found, control)
"""


def test_compiles_once_without_fused_multiply_adds(tmp_path):
    """A fresh cache: the first process compiles, says so on stderr, and its
    machine code has no fused multiply-add (numba emits fmul/fadd without
    LLVM's `contract` flag when fastmath is off, so nothing is fused even
    where the CPU has FMA; a fastmath control shows the check sees one);
    the second process loads the kernels from the cache, silently."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path),
               PYTHONPATH=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    cold = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, timeout=600)
    assert cold.returncode == 0, cold.stderr[-3000:]
    took, found, control = cold.stdout.split()
    assert "compiling the native engine, once" in cold.stderr
    assert int(found) == 0
    if "fma" in Path("/proc/cpuinfo").read_text().split():
        assert int(control) > 0
    code = "import time; t = time.perf_counter(); from beyond_grid.native import geometry as G; " \
           "G.ensure_compiled(); print(time.perf_counter() - t)"
    warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert warm.returncode == 0 and "compiling" not in warm.stderr
    assert float(warm.stdout) < float(took)
