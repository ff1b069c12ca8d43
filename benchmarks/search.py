"""Search throughput with and without the behavioural memo, per game, in one run.

    python benchmarks/search.py [GAME ...|all] [--seconds 120] [--workers 2] [--candidates 60]
                                [--speedup]

Per game, the game's own policy (the baseline) is scored once first and its
scores handed to every run below (`SearchConfig.baseline_scores`): they are
deterministic, and in Hide or Seek scoring them takes longer than a
two-minute budget. Then:

1. Two searches of `--seconds` on `--workers` forked workers, one with the
   memo (the default, beyond_grid.memo) and one with `--no-memo`: tests per
   core-second (tests / (workers x wall seconds)), tests per CPU-second
   (the workers' own CPU time, which other load on a shared machine cannot
   inflate), rollouts per test, frames simulated per test, recorded calls
   checked per test, the memo's hit rate (rollouts that simulated no frame),
   and the ratio memo / no-memo of tests per core-second; and the limit: the
   workers' microseconds per simulated frame against the frame cost at which
   the run's simulated frames per test would reach the paper's rate.
2. The same first `--candidates` candidates scored both ways on one worker
   (a fixed amount of work, rollout for rollout the same: with two workers the
   seed orders depend on timing): the wall-time ratio, and whether both give
   the same best, per-seed scores, test and rollout counts (they must: the
   memo changes no score).
3. With `--speedup`: those candidates on 1 worker and on 2 (the pool's
   scaling, estimated as if each worker had a core), and the memo's hit
   rate and the workers' CPU time on each: one worker sees every candidate,
   as a memo shared by the workers would (or routing each seed's rollouts to
   one worker), so the difference bounds what sharing could save.

The anchor is the paper's laptop: about 1.99e6 policy tests per game in 20
minutes on 12 cores, some 138 tests per core-second; search averaged 1.07
rollouts per test. The goal set for the memo: the median over the 14 games
of tests per core-second at least 138 in two-minute searches on two
workers, and at least 10x over --no-memo where behaviours repeat.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid.engines import engine_factory  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402
from synth.search import SearchConfig, search  # noqa: E402

PAPER_TESTS_PER_CORE_S = 1.99e6 / (20 * 60 * 12)
PAPER_ROLLOUTS_PER_TEST = 1.07
MEMO_MB = 2048.0
REFERENCE = engine_factory("pybullet")      # the memo is the reference engine's


def run_config(known: dict | None, **kw) -> SearchConfig:
    """A benchmark search's configuration: no held-out scoring or snapshots,
    the baseline's `known` scores (baseline_scores) standing for its rollouts."""
    return SearchConfig(heldout=False, snapshot_every=1e9, baseline=known is not None,
                        baseline_scores=known, **kw)


def baseline_scores(spec, workers: int, factory=REFERENCE) -> tuple[dict | None, float]:
    """The game's own policy on every seed, scored once for all of a game's
    runs (its scores are deterministic: each run takes them as given, so no
    budget goes to scoring it again); (scores or None, seconds)."""
    t0 = time.perf_counter()
    res = search(spec, SearchConfig(max_candidates=0, workers=workers, heldout=False, memo_mb=0.0,
                                    snapshot_every=1e9), game_factory=factory)
    got = None if res.baseline is None else {int(k): v for k, v in res.baseline.scores.items()}
    return got, time.perf_counter() - t0


def budget_run(spec, seconds: float, workers: int, memo_mb: float, known: dict | None,
               factory=REFERENCE) -> dict:
    t0 = time.perf_counter()
    res = search(spec, run_config(known, minutes=seconds / 60.0, workers=workers, memo_mb=memo_mb),
                 game_factory=factory)
    wall = time.perf_counter() - t0
    c = res.counters
    tested = max(1, c["tested"])
    core_s = max(1, workers) * res.elapsed
    return {
        "wall": wall, "elapsed": res.elapsed, "tested": c["tested"], "size": res.size,
        "tests_per_core_s": c["tested"] / core_s,
        "tests_per_cpu_s": c["tested"] / max(1e-9, c["cpu_s"]),
        "rollouts_per_test": c["rollouts"] / tested,
        "frames_per_test": c["frames"] / tested,
        "simulated_per_test": c["frames_simulated"] / tested,
        "checked_per_test": c["calls_checked"] / tested,
        "hit_rate": c["memo_hits"] / max(1, c["rollouts"]),
        "rollout_ms": 1000 * c["sim_s"] / max(1, c["rollouts"]),
        # the workers' time per simulated frame (checks included), and the
        # frame cost at which this run's simulated frames per test would give
        # the paper's laptop's tests per core-second
        "us_per_simulated_frame": 1e6 * c["sim_s"] / max(1, c["frames_simulated"]),
        "needed_us_per_frame": 1e6 / (PAPER_TESTS_PER_CORE_S * max(1.0, c["frames_simulated"] / tested)),
        "best": None if res.best is None else res.best.score,
        "program": None if res.best is None else res.best.program,
        "load": os.getloadavg()[0],
    }


def same_work(spec, candidates: int, workers: int, known: dict | None) -> dict:
    """The first `candidates` candidates, with and without the memo."""
    out = {}
    for memo_mb in (MEMO_MB, 0.0):
        t0 = time.perf_counter()
        res = search(spec, run_config(known, max_candidates=candidates, workers=workers, memo_mb=memo_mb),
                     game_factory=REFERENCE)
        out[memo_mb] = (time.perf_counter() - t0, res)
    (tm, rm), (tp, rp) = out[MEMO_MB], out[0.0]
    same = (rm.best is None and rp.best is None) or (
        rm.best is not None and rp.best is not None and rm.best.program == rp.best.program
        and rm.best.scores == rp.best.scores and rm.counters["tested"] == rp.counters["tested"]
        and rm.counters["rollouts"] == rp.counters["rollouts"])
    cm, cp = rm.counters["cpu_s"], rp.counters["cpu_s"]
    return {"t_memo": tm, "t_plain": tp, "ratio": tp / tm, "same": same, "n": rp.counters["tested"],
            "cpu_memo": cm, "cpu_plain": cp, "cpu_ratio": cp / max(1e-9, cm),
            "sim_share": rm.counters["frames_simulated"] / max(1, rp.counters["frames_simulated"])}


def speedup(spec, candidates: int, known: dict | None) -> dict:
    """The first `candidates` candidates (with the memo) on 1 worker and on 2:
    the pool's scaling, and what one memo shared by both workers would save.
    One worker sees every candidate, as a shared memo would: its hit rate and
    CPU time are what sharing (or routing every rollout of a seed to one
    worker) could reach at best, for free."""
    out = {}
    for w in (1, 2):
        res = search(spec, run_config(known, max_candidates=candidates, workers=w),
                     game_factory=REFERENCE)
        out[w] = res.counters
    c1, c2 = out[1], out[2]
    d1 = c1["cpu_s"] + c1["wait_s"]
    d2 = (c2["cpu_s"] + c2["wait_s"]) / 2
    return {"dedicated_speedup": d1 / max(1e-9, d2),
            "hit_rate_1": c1["memo_hits"] / max(1, c1["rollouts"]),
            "hit_rate_2": c2["memo_hits"] / max(1, c2["rollouts"]),
            "cpu_1": c1["cpu_s"], "cpu_2": c2["cpu_s"],
            "shared_memo_saving": 1.0 - c1["cpu_s"] / max(1e-9, c2["cpu_s"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("games", nargs="*", default=["all"], help="game names, or all (default)")
    ap.add_argument("--seconds", type=float, default=120.0, help="search budget per game and mode (default 120)")
    ap.add_argument("--workers", type=int, default=2, help="workers (default 2)")
    ap.add_argument("--candidates", type=int, default=60,
                    help="candidates in the fixed-work comparison (default 60; 0 skips it)")
    ap.add_argument("--speedup", action="store_true",
                    help="also compare 1 and 2 workers (scaling; what a shared memo would save)")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    games = game_names() if args.games == ["all"] else args.games
    print(f"search benchmark: {args.seconds:g} s per game and mode on {args.workers} worker(s); "
          f"{os.cpu_count()} cores here", flush=True)
    rows = []
    for name in games:
        spec = load_game_spec(name)
        known, base_s = baseline_scores(spec, args.workers)
        print(f"\n{spec.name}: baseline scored once in {base_s:.0f} s (not in either run's budget)", flush=True)
        m = budget_run(spec, args.seconds, args.workers, MEMO_MB, known)
        p = budget_run(spec, args.seconds, args.workers, 0.0, known)
        row = {"game": spec.name, "memo": m, "plain": p, "baseline_s": base_s,
               "ratio": m["tests_per_core_s"] / max(1e-9, p["tests_per_core_s"])}
        if args.candidates:
            row["work"] = same_work(spec, args.candidates, 1, known)
        if args.speedup:
            row.update(speedup(spec, args.candidates or 30, known))
        rows.append(row)
        print(f"{spec.name}: memo {m['tested']} tests (size {m['size']}, best {m['best']}), "
              f"no memo {p['tested']} tests (size {p['size']}, best {p['best']})")
        for label, r in (("memo", m), ("no memo", p)):
            print(f"  {label:8s} tests/core-s {r['tests_per_core_s']:8.2f}  tests/CPU-s {r['tests_per_cpu_s']:8.2f}  "
                  f"rollouts/test {r['rollouts_per_test']:5.2f}  frames/test {r['frames_per_test']:8.0f}  "
                  f"simulated/test {r['simulated_per_test']:8.0f}  checked/test {r['checked_per_test']:8.0f}  "
                  f"hit rate {r['hit_rate']:5.2f}  load {r['load']:.1f}")
        print(f"  ratio memo / no memo (tests per core-second): {row['ratio']:.2f}x; "
              f"paper's laptop {PAPER_TESTS_PER_CORE_S:.0f}/core-s: "
              f"ours {m['tests_per_core_s'] / PAPER_TESTS_PER_CORE_S:.3f} of it")
        print(f"  the limit: {m['us_per_simulated_frame']:.0f} us per simulated frame (checks included) where "
              f"{m['needed_us_per_frame']:.2f} us would reach {PAPER_TESTS_PER_CORE_S:.0f}/core-s "
              f"({m['us_per_simulated_frame'] / m['needed_us_per_frame']:.0f}x over)", flush=True)
        if "work" in row:
            w = row["work"]
            print(f"  same {w['n']} candidates: {w['t_plain']:.1f} s without, {w['t_memo']:.1f} s with the memo "
                  f"({w['ratio']:.2f}x wall; worker CPU {w['cpu_plain']:.1f} s vs {w['cpu_memo']:.1f} s, "
                  f"{w['cpu_ratio']:.2f}x; {100 * w['sim_share']:.0f}% of the frames simulated); "
                  f"same results: {'yes' if w['same'] else 'NO'}", flush=True)
        if "dedicated_speedup" in row:
            print(f"  1 vs 2 workers, same {args.candidates or 30} candidates: {row['dedicated_speedup']:.2f}x "
                  f"(a core each); hit rate {row['hit_rate_1']:.3f} on 1 worker, {row['hit_rate_2']:.3f} on 2 "
                  f"(own memos); worker CPU {row['cpu_1']:.1f} s vs {row['cpu_2']:.1f} s: one shared memo "
                  f"would save {100 * row['shared_memo_saving']:.1f}% at most", flush=True)
    print("\nsummary (tests per core-second)")
    print(f"{'game':16s} {'memo':>8s} {'no memo':>8s} {'ratio':>6s} {'CPU ratio':>9s} {'hit rate':>8s} "
          f"{'sim/test':>9s} {'us/frame':>8s} {'needed':>7s} {'work CPU':>9s} {'same':>5s}")
    for r in rows:
        w = r.get("work", {})
        m = r["memo"]
        cpu = m["tests_per_cpu_s"] / max(1e-9, r["plain"]["tests_per_cpu_s"])
        print(f"{r['game']:16s} {m['tests_per_core_s']:8.2f} {r['plain']['tests_per_core_s']:8.2f} "
              f"{r['ratio']:6.2f} {cpu:9.2f} {m['hit_rate']:8.2f} {m['simulated_per_test']:9.0f} "
              f"{m['us_per_simulated_frame']:8.0f} {m['needed_us_per_frame']:7.2f} "
              f"{w.get('cpu_ratio', float('nan')):9.2f} {('yes' if w.get('same') else 'NO') if w else '-':>5s}")
    med = statistics.median(r["memo"]["tests_per_core_s"] for r in rows)
    print(f"median tests per core-second with the memo: {med:.2f} (goal {PAPER_TESTS_PER_CORE_S:.0f}); "
          f"median ratio {statistics.median(r['ratio'] for r in rows):.2f}x (goal 10x where behaviours repeat)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0 if all(r.get("work", {}).get("same", True) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
