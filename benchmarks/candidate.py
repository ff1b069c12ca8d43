"""A candidate's cost before its first frame, native engine against the reference, per game.

    python benchmarks/candidate.py [GAME ...] [--candidates 300] [--repeats 3] [--json F]

What a search worker pays for each candidate before simulating anything:
from the program's text (as the worker receives it) to an episode on the
first evaluation seed ready to play its first frame. The reference
(pybullet engine): `Game.compile` (parse, type check, Python codegen,
`compile()`) and `Game.episode` (the seed's initial state, a `Sim`). The
native engine: `NativeGame.compile` (parse, type check, bytecode; no Python
function) and `NativeGame.episode` with its native view and loop built
(a copy of the seed's cached native start state). The candidates are the
search's own (`synth.counts.sample_candidates`), each compiled once per
repeat with the compiler's cache emptied first; the best repeat is kept.
Printed per game: microseconds per candidate for each engine, the ratio,
and the mean against the native-engine issue's goal (<= 30 us).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dsl  # noqa: E402
from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.native.game import ensure_compiled  # noqa: E402
from beyond_grid.registry import game_names  # noqa: E402
from dsl import compiler as _compiler  # noqa: E402
from synth.counts import sample_candidates  # noqa: E402

GOAL_US = 30.0


def _reference(game, texts, seed):
    for t in texts:
        game.episode(seed, game.compile(t))


def _native(game, texts, seed):
    for t in texts:
        game.episode(seed, game.compile(t))._native()


def per_candidate_us(game, texts, seed, prepare, repeats: int) -> float:
    prepare(game, texts[:2], seed)              # the seed's level, world and start cached, as in a search
    best = float("inf")
    for _ in range(repeats):
        _compiler._CACHE.clear()
        t0 = time.perf_counter()
        prepare(game, texts, seed)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / len(texts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games (default: all 14)")
    ap.add_argument("--candidates", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="also write the rows here")
    a = ap.parse_args(argv)
    ensure_compiled()
    print(f"{'game':18s} {'reference us':>13s} {'native us':>10s} {'ratio':>7s}")
    rows = []
    for name in a.games or game_names():
        ref, nat = load_game(name, engine="pybullet"), load_game(name, engine="native")
        texts = [dsl.to_text(c) for c in sample_candidates(ref.spec, a.candidates)]
        seed = ref.spec.seeds[0]
        r = per_candidate_us(ref, texts, seed, _reference, a.repeats)
        n = per_candidate_us(nat, texts, seed, _native, a.repeats)
        rows.append({"game": name, "candidates": len(texts), "reference_us": r, "native_us": n, "ratio": r / n})
        print(f"{name:18s} {r:13.1f} {n:10.1f} {r / n:6.1f}x", flush=True)
        ref.close()
        nat.close()
    mean = statistics.mean(row["native_us"] for row in rows)
    print(f"mean per candidate: reference {statistics.mean(row['reference_us'] for row in rows):.1f} us, "
          f"native {mean:.1f} us; goal: <= {GOAL_US:.0f} us: {'met' if mean <= GOAL_US else 'not met'}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
