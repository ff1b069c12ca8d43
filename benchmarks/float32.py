"""What float64 changes: the original files' active policies scored with this
engine's float64 state, and again with the state rounded to float32 after
every frame, on every evaluation seed.

The original computes in C# `float` (MathF): every intermediate result is
rounded to float32. This engine computes in float64. A full float32 engine
would round every operation; this measurement rounds what carries from frame
to frame (State._f: positions, headings, velocities, hit points), which is
where a difference of precision compounds. If the scores move under it, the
exact precision decides outcomes on those seeds; if they do not, float64
cannot explain a difference from the paper's cells there. docs/fidelity.md
("float32") records the figures and the decision.

    python benchmarks/float32.py [--games Chase,Vacuum] [--workers 2] [--policy original] [--seeds N]
"""
from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.registry import game_names  # noqa: E402


def _scores(job: tuple[str, str, bool, int]) -> tuple[str, bool, list[float]]:
    name, which, rounded, nseeds = job
    game = load_game(name)
    policy = game.compile(game.spec.named_policy(which), origin=f"{game.spec.file}: {which}")
    out = []
    for seed in game.spec.first_seeds(nseeds or None):
        ep = game.episode(seed, policy)
        if not rounded:
            out.append(float(ep.run()))
            continue
        f = ep.state._f
        f[:] = f.astype(np.float32)
        while not ep.done:
            ep.step()
            f = ep.state._f            # the state's array (a destroy or create may replace it)
            f[:] = f.astype(np.float32)
        out.append(float(ep.score))
    return name, rounded, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", default=",".join(game_names()), help="comma-separated games (default: all 14)")
    ap.add_argument("--policy", default="original", help="the named policy to score (default: original)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=0, help="the first N evaluation seeds (default: all)")
    a = ap.parse_args(argv)
    games = [g for g in a.games.split(",") if g]
    t0 = time.perf_counter()
    jobs = [(g, a.policy, r, a.seeds) for g in games for r in (False, True)]
    res: dict[tuple[str, bool], list[float]] = {}
    with ProcessPoolExecutor(a.workers) as ex:
        for name, rounded, scores in ex.map(_scores, jobs):
            res[(name, rounded)] = scores
    print("| game | float64 min / mean | float32-rounded state min / mean | seeds that differ |")
    print("|---|---|---|---|")
    for g in games:
        s64, s32 = res[(g, False)], res[(g, True)]
        diff = sum(x != y for x, y in zip(s64, s32))
        print(f"| {g} | {min(s64):g} / {sum(s64) / len(s64):.2f} | {min(s32):g} / {sum(s32) / len(s32):.2f} "
              f"| {diff} of {len(s64)} |")
    print(f"({time.perf_counter() - t0:.0f} s, {a.workers} workers, policy {a.policy})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
