"""What float64 changes: the original files' active policies scored with this
engine's float64 state, and again with the state rounded to float32 after
every frame, on every evaluation seed.

The original computes in C# `float` (MathF): every intermediate result is
rounded to float32. This engine computes in float64. A full float32 engine
would round every operation; this measurement rounds what carries from frame
to frame (State._f: positions, headings, velocities, hit points), which is
where a difference of precision compounds. If the scores move under it, the
exact precision decides outcomes on those seeds; if they do not, float64
cannot explain a difference from the paper's cells there. Each seed is
played both ways in lockstep, and the largest gap between the two runs'
positions is printed too (it shows the rounding is live, and how far the
trajectories part). docs/fidelity.md ("float32") records the figures and
the decision.

    python benchmarks/float32.py [--games Chase,Vacuum] [--workers 2] [--policy original] [--seeds N]
"""
from __future__ import annotations

import argparse
import functools
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402


def _round(ep) -> None:
    """The episode's carried state rounded to float32, in the state's arrays
    and in the simulation's working copies of them (Sim reads its lists, not
    the arrays: `reload` makes it read the rounded values)."""
    f = ep.state._f                    # the state's array (a destroy or create may replace it)
    f[:] = f.astype(np.float32)
    ep.sim.reload()


@functools.cache
def _game(name: str, which: str):
    game = load_game(name, engine="pybullet")      # the reference (its Sim is rounded)
    return game, game.compile(game.spec.named_policy(which), origin=f"{game.spec.file}: {which}")


def _pair(job: tuple[str, str, int]) -> tuple[str, int, float, float, float]:
    """One seed played twice in lockstep, float64 and float32-rounded: the
    two scores and the largest gap between the two runs' positions."""
    name, which, seed = job
    game, policy = _game(name, which)
    a, b = game.episode(seed, policy), game.episode(seed, policy)
    _round(b)
    gap = 0.0
    while not (a.done and b.done):
        if not a.done:
            a.step()
        if not b.done:
            b.step()
            _round(b)
        sa, sb = a.state, b.state
        n = min(sa.n, sb.n)
        if n:
            gap = max(gap, float(np.nanmax(np.abs(sa.x[:n] - sb.x[:n]))),
                      float(np.nanmax(np.abs(sa.y[:n] - sb.y[:n]))))
    return name, seed, float(a.score), float(b.score), gap


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", default=",".join(game_names()), help="comma-separated games (default: all 14)")
    ap.add_argument("--policy", default="original", help="the named policy to score (default: original)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=0, help="the first N evaluation seeds (default: all)")
    a = ap.parse_args(argv)
    games = [g for g in a.games.split(",") if g]
    t0 = time.perf_counter()
    jobs = [(g, a.policy, seed) for g in games for seed in load_game_spec(g).first_seeds(a.seeds or None)]
    res: dict[str, list[tuple[float, float, float]]] = {g: [] for g in games}
    with ProcessPoolExecutor(a.workers) as ex:
        for name, _seed, s64, s32, gap in ex.map(_pair, jobs, chunksize=4):
            res[name].append((s64, s32, gap))
    print("| game | float64 min / mean | float32-rounded state min / mean | seeds that differ | largest position gap |")
    print("|---|---|---|---|---|")
    for g in games:
        s64 = [r[0] for r in res[g]]
        s32 = [r[1] for r in res[g]]
        diff = sum(x != y for x, y in zip(s64, s32))
        gap = max(r[2] for r in res[g])
        print(f"| {g} | {min(s64):g} / {sum(s64) / len(s64):.2f} | {min(s32):g} / {sum(s32) / len(s32):.2f} "
              f"| {diff} of {len(s64)} | {gap:.2g} |")
    print(f"({time.perf_counter() - t0:.0f} s, {a.workers} workers, policy {a.policy})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
