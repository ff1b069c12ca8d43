"""Auto sketching against plain search at the same budget, per game, in one
run: the best min score each finds, their ratio, and policy tests per second.

    python benchmarks/autosketch.py [--games ButtonCheese,MouseCats,Pathfinding | --games all]
                                    [--minutes 2] [--workers 1] [--seeds N] [--json FILE]

For each game the plain search (`synth.search`, the game's bound) and the
auto sketch (`synth.autosketch`, default options: a quarter of the budget
plain, then sketches punched into the best programs) run one after the
other with the same budget, workers and seeds, neither scoring held-out
seeds. The ratio is auto / plain min score where the plain score is
positive (else the difference is printed). On a machine shared with other
work, compare the two columns of one run, not runs with each other.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid.engines import game_from_source  # noqa: E402
from beyond_grid.registry import game_files, load_game_spec  # noqa: E402
from synth.autosketch import AutoConfig, autosketch  # noqa: E402
from synth.search import SearchConfig, search  # noqa: E402

DEFAULT_GAMES = ("ButtonCheese", "MouseCats", "Pathfinding")


def one(spec, kind: str, minutes: float, workers: int, seeds: int | None) -> dict:
    cfg = SearchConfig(minutes=minutes, workers=workers, seeds=seeds, heldout=False, snapshot_every=1e9)
    t0 = time.perf_counter()
    if kind == "plain":
        res = search(spec, cfg, game_factory=game_from_source)
        extra: dict = {}
    else:
        res = autosketch(spec, cfg, AutoConfig(), game_factory=game_from_source)
        extra = {"sketches": len(res.sketches), "plain_tested": res.plain_tested,
                 "source": res.best.source if res.best else None}
    wall = time.perf_counter() - t0
    tested = res.counters["tested"]
    return {"kind": kind, "score": None if res.best is None else res.best.score,
            "program": None if res.best is None else res.best.program,
            "size": None if res.best is None else res.best.size, "tested": tested,
            "rollouts": res.counters["rollouts"], "elapsed": res.elapsed, "wall": wall,
            "tests_per_s": tested / max(1e-9, res.elapsed), "load": os.getloadavg()[0], **extra}


def _fmt(x) -> str:
    return "-" if x is None else format(x, "g")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", default=",".join(DEFAULT_GAMES), help="comma-separated names, or all")
    ap.add_argument("--minutes", type=float, default=2.0, help="budget of each run (default 2)")
    ap.add_argument("--workers", type=int, default=1, help="worker processes of each run (default 1)")
    ap.add_argument("--seeds", type=int, default=None, help="the first N evaluation seeds (default all)")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the rows as JSON")
    args = ap.parse_args(argv)
    names = list(game_files()) if args.games == "all" else [g.strip() for g in args.games.split(",") if g.strip()]
    try:
        specs = [load_game_spec(n) for n in names]
    except Exception as exc:
        print(f"error: --games: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if not args.minutes > 0 or args.workers < 0:
        print("error: --minutes must be positive and --workers at least 0", file=sys.stderr)
        return 2
    print(f"auto sketch vs plain search: {args.minutes:g} min each, {args.workers} worker(s), "
          f"{'all' if args.seeds is None else args.seeds} seeds; {os.cpu_count()} cores here", flush=True)
    rows = []
    for spec in specs:
        plain = one(spec, "plain", args.minutes, args.workers, args.seeds)
        auto = one(spec, "auto", args.minutes, args.workers, args.seeds)
        p, a = plain["score"], auto["score"]
        if p is not None and a is not None and p > 0:
            ratio = f"ratio {a / p:.3f}"
        elif p is not None and a is not None:
            ratio = f"difference {a - p:+g}"
        else:
            ratio = "ratio -"
        rows.append({"game": spec.name, "plain": plain, "auto": auto})
        print(f"\n{spec.name}: plain min {_fmt(p)}, auto sketch min {_fmt(a)} ({ratio})")
        print(f"  plain  {plain['tested']:7d} tests  {plain['tests_per_s']:7.2f}/s  size {_fmt(plain['size'])}: "
              f"{plain['program']}")
        print(f"  auto   {auto['tested']:7d} tests  {auto['tests_per_s']:7.2f}/s  size {_fmt(auto['size'])}, "
              f"{auto['sketches']} sketches, best from {auto['source']}: {auto['program']}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
