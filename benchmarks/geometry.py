"""The static geometry's calls, reference (pybullet) against native (numba),
in one run: microseconds per `sweep_many` (maxDirection's 32 rays), per
single `sweep` and per `move_hits`, per game (the first evaluation seed's
level, the game's first caster radius), and the ratios. Native is timed two
ways: called from Python (NativeWorld's methods: the call's boxing costs
about 1 us) and from compiled code, as the native frame loop will call it
(`in numba`).

    python benchmarks/geometry.py [--games hide,seek] [--n 2000]

Inputs are what the engine asks: rays from random points of the arena with
the bounds' distance as their limit, moves of 0.04 * speed from points near
tiles (the engine asks move_hits only there). Games without solid tiles are
skipped (the engine never asks their World anything).
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np
from numba import njit

from beyond_grid import movement as mv
from beyond_grid.engines import load_game
from beyond_grid.native import geometry as G
from beyond_grid.native.geometry import NativeWorld, ensure_compiled
from beyond_grid.registry import game_names
from beyond_grid.world import World
from dsl.grammar import DIRECTION_ORDER, DIRECTION_STEP


def _per_call_us(fn, args, repeats=3):
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for a in args:
            fn(*a)
        best = min(best, time.perf_counter() - t)
    return best / len(args) * 1e6


@njit
def _loop_many(grid, rad, X, Y, UX, UY, r, LIM):
    acc = 0.0
    for k in range(X.shape[0]):
        acc += G.sweep_many(grid, rad, X[k], Y[k], UX[k], UY[k], r, LIM[k])[0]
    return acc


@njit
def _loop_one(grid, rad, X, Y, UX, UY, r, LIM):
    acc = 0.0
    for k in range(X.shape[0]):
        acc += G.sweep(grid, rad, X[k], Y[k], UX[k], UY[k], r, LIM[k])
    return acc


@njit
def _loop_moves(grid, X, Y, DX, DY, r):
    acc = 0
    for k in range(X.shape[0]):
        acc += G.move_hits(grid, X[k], Y[k], DX[k], DY[k], r).shape[0]
    return acc


def _in_numba_us(fn, args, n, repeats=3):
    fn(*args)
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t)
    return best / n * 1e6


def inputs(w, r, n, rs):
    lo_x, hi_x, lo_y, hi_y = -w.width / 2 + r, w.width / 2 - r, -w.height / 2 + r, w.height / 2 - r
    ks = np.array(DIRECTION_ORDER) * DIRECTION_STEP
    many, one, moves = [], [], []
    cells = list(zip(*np.nonzero(w.solid)))
    for _ in range(n):
        x, y = float(rs.uniform(lo_x, hi_x)), float(rs.uniform(lo_y, hi_y))
        a = float(rs.uniform(0, 2 * math.pi))
        ux, uy = np.cos(a + ks), np.sin(a + ks)
        lim = np.minimum(np.where(ux > 0, hi_x - x, lo_x - x) / ux, np.where(uy > 0, hi_y - y, lo_y - y) / uy)
        many.append((x, y, ux, uy, r, lim))
        c, s = math.cos(a), math.sin(a)
        one.append((x, y, c, s, r, mv.bound_hit(x, y, c, s, r, w.width / 2, w.height / 2)))
        i, j = cells[rs.integers(len(cells))]
        e = 0.5 + r + 0.06
        mx = min(max(j + 0.5 - w.ox + float(rs.uniform(-e, e)), lo_x), hi_x)
        my = min(max(i + 0.5 - w.oy + float(rs.uniform(-e, e)), lo_y), hi_y)
        moves.append((mx, my, 0.04 * c, 0.04 * s, r))
    return many, one, moves


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", default="", help="comma-separated game names (default: every game with tiles)")
    ap.add_argument("--n", type=int, default=2000, help="calls of each kind per game")
    args = ap.parse_args(argv)
    t = ensure_compiled()
    print(f"native kernels ready in {t:.2f} s")
    names = args.games.split(",") if args.games else game_names()
    print("us per call: reference / native from Python / native in numba, and reference / native-in-numba")
    print(f"{'game':<14}" + "".join(f"{h:>36}" for h in ("sweep_many (32 rays)", "sweep", "move_hits")))
    for name in names:
        g = load_game(name, engine="pybullet")
        seed = g.spec.seeds[0]
        lv = g.level(seed)
        solid = np.asarray(lv.solid, dtype=bool)
        if not solid.any():
            continue
        r = float(g.radii[0])
        w = World(solid, g.width, g.height, g.radii)
        nw = NativeWorld(solid, g.width, g.height, g.radii)
        many, one, moves = inputs(w, r, args.n, np.random.default_rng(seed))
        for a in many[:50]:                  # build the meshes, warm the caches
            w.sweep_many(*a)
            nw.sweep_many(*a)
        rad = nw.tables(r)
        n = len(many)
        col = [np.array(c) for c in zip(*[(a[0], a[1]) for a in many])]
        cols = (col[0], col[1], np.array([a[2] for a in many]), np.array([a[3] for a in many]), r,
                np.array([a[5] for a in many]))
        ones = [np.array([a[k] for a in one]) for k in range(4)] + [r, np.array([a[5] for a in one])]
        mvs = [np.array([a[k] for a in moves]) for k in range(4)] + [r]
        inner = (_in_numba_us(_loop_many, (nw.grid, rad, *cols), n),
                 _in_numba_us(_loop_one, (nw.grid, rad, *ones), n),
                 _in_numba_us(_loop_moves, (nw.grid, *mvs), n))
        row = []
        for (ref, nat, xs), c in zip(((w.sweep_many, nw.sweep_many, many), (w.sweep, nw.sweep, one),
                                      (w.move_hits, nw.move_hits, moves)), inner):
            row.append((_per_call_us(ref, xs), _per_call_us(nat, xs), c))
        print(f"{g.spec.name:<14}" + "".join(f"{a:>9.2f}/{b:.2f}/{c:.2f} = {a / c:>6.0f}x" for a, b, c in row))
        w.close()


if __name__ == "__main__":
    main()
