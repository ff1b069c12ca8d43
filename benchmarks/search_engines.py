"""Search throughput, native engine against the reference, per game, in one run.

    python benchmarks/search_engines.py [GAME ...] [--seconds 120] [--workers 2] [--json F]

Per game (all 14 by default): the game's own policy (the baseline) is
scored once and its scores handed to both runs (`SearchConfig.baseline_scores`,
as benchmarks/search.py does: in the long games scoring it would eat a
short budget). Then two searches of `--seconds` on `--workers` forked
workers: the reference engine as it runs today (pybullet, with its
behavioural memo) and the native engine (no memo). Printed per game: tests
per core-second (tests / (workers x wall seconds)) for each, the ratio,
the size each reached and each best score (the native search tests the
same candidates in the same order, more of them); then the mean over the
games against the native-engine issue's goal (mean >= 276 tests per
core-second, twice the paper's 138).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.search import MEMO_MB, PAPER_TESTS_PER_CORE_S, baseline_scores, budget_run  # noqa: E402
from beyond_grid.engines import engine_factory  # noqa: E402
from beyond_grid.native.game import ensure_compiled  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402

GOAL = 2 * PAPER_TESTS_PER_CORE_S


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games (default: all 14)")
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="also write the rows here")
    a = ap.parse_args(argv)
    ensure_compiled()                  # in the parent, before the pools fork
    ref, nat = engine_factory("pybullet"), engine_factory("native")
    print(f"{'game':18s} {'reference t/core-s':>19s} {'native t/core-s':>16s} {'ratio':>7s} "
          f"{'size ref':>8s} {'size nat':>8s}  best")
    rows = []
    for name in a.games or game_names():
        spec = load_game_spec(name)
        known, _ = baseline_scores(spec, a.workers, nat)
        r = budget_run(spec, a.seconds, a.workers, MEMO_MB, known, ref)
        n = budget_run(spec, a.seconds, a.workers, 0.0, known, nat)
        ratio = n["tests_per_core_s"] / max(1e-9, r["tests_per_core_s"])
        row = {"game": name, "reference": r, "native": n, "ratio": ratio}
        rows.append(row)
        print(f"{name:18s} {r['tests_per_core_s']:19.1f} {n['tests_per_core_s']:16.1f} {ratio:6.1f}x "
              f"{r['size']:8d} {n['size']:8d}  ref {r['best']} / native {n['best']}", flush=True)
    ref_mean = statistics.mean(r["reference"]["tests_per_core_s"] for r in rows)
    nat_mean = statistics.mean(r["native"]["tests_per_core_s"] for r in rows)
    print(f"mean tests per core-second: reference {ref_mean:.1f}, native {nat_mean:.1f} "
          f"({nat_mean / max(1e-9, ref_mean):.1f}x); goal: mean >= {GOAL:.0f}: "
          f"{'met' if nat_mean >= GOAL else 'not met'}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
