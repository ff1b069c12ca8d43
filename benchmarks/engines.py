"""Microseconds per frame, native engine against the reference (pybullet),
whole rollouts, both engines in the same run.

    python benchmarks/engines.py [GAME ...] [--seeds 2] [--candidates 4] [--frames N] [--repeats 3] [--json F]

Per game (all 14 by default), the reference policy and `--candidates` of the
search's first candidates (spread over its first 600) play the first
`--seeds` evaluation seeds, capped at `--frames` (default: the game's own
length), in both engines, with the settled jump off (every frame is
simulated: the figure is the cost of a frame, not of an episode). The
scores are checked equal, bit for bit. Timed: each engine's rollouts of a
game, the fastest of `--repeats` passes (against other load on a shared
machine); per frame = time / frames simulated. Printed per game: frames,
reference and native us per frame, and the ratio; then the median and
the least ratio over the games (the native-engine issue's goal: median
>= 20x, every game >= 10x). The native kernels are compiled (or loaded
from numba's cache) before anything is timed.
"""
from __future__ import annotations

import argparse
import json
import statistics
import struct
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dsl  # noqa: E402
from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.native.game import ensure_compiled  # noqa: E402
from beyond_grid.registry import game_names  # noqa: E402
from synth.counts import sample_candidates  # noqa: E402


def _bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def _pass(game, policies, seeds, frames) -> tuple[float, int, list[float]]:
    scores = []
    n = 0
    t0 = time.perf_counter()
    for p in policies:
        for s in seeds:
            ep = game.episode(s, p, frames=frames)
            scores.append(ep.run(jump=False))
            n += ep.frame
    return time.perf_counter() - t0, n, scores


def measure(name: str, n_seeds: int, n_cand: int, frames: int | None, repeats: int) -> dict:
    ref, nat = load_game(name, engine="pybullet"), load_game(name, engine="native")
    texts = [ref.spec.named_policy("reference")] + [dsl.to_text(c) for c in sample_candidates(ref.spec, n_cand, 600)]
    seeds = ref.spec.seeds[:n_seeds]
    pr = [ref.compile(t) for t in texts]
    pn = [nat.compile(t) for t in texts]
    _pass(nat, pn, seeds[:1], 10)                  # the policies' bytecode, outside the timing
    best = {"reference": float("inf"), "native": float("inf")}
    got: dict = {}
    for _ in range(repeats):
        for label, game, pols in (("reference", ref, pr), ("native", nat, pn)):
            t, n, scores = _pass(game, pols, seeds, frames)
            best[label] = min(best[label], t)
            got[label] = (n, scores)
    (n_ref, s_ref), (n_nat, s_nat) = got["reference"], got["native"]
    if n_ref != n_nat or [_bits(x) for x in s_ref] != [_bits(x) for x in s_nat]:
        raise SystemExit(f"{name}: the engines differ: reference {s_ref} ({n_ref} frames), "
                         f"native {s_nat} ({n_nat} frames)")
    us_ref = 1e6 * best["reference"] / n_ref
    us_nat = 1e6 * best["native"] / n_nat
    return {"game": name, "frames": n_ref, "policies": len(texts), "reference_us": us_ref,
            "native_us": us_nat, "ratio": us_ref / us_nat}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games (default: all 14)")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--candidates", type=int, default=4, help="search candidates besides the reference policy")
    ap.add_argument("--frames", type=int, default=None, help="cap each rollout at this many frames")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="also write the rows here")
    a = ap.parse_args(argv)
    t = ensure_compiled()
    print(f"native kernels ready in {t:.1f} s")
    print(f"{'game':18s} {'frames':>8s} {'reference us/f':>15s} {'native us/f':>12s} {'ratio':>7s}")
    rows = []
    for name in a.games or game_names():
        r = measure(name, a.seeds, a.candidates, a.frames, a.repeats)
        rows.append(r)
        print(f"{r['game']:18s} {r['frames']:8d} {r['reference_us']:15.1f} {r['native_us']:12.2f} "
              f"{r['ratio']:6.1f}x", flush=True)
    ratios = [r["ratio"] for r in rows]
    print(f"median ratio {statistics.median(ratios):.1f}x, least {min(ratios):.1f}x "
          f"({min(rows, key=lambda r: r['ratio'])['game']}); goal: median >= 20x, every game >= 10x")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
