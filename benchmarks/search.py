"""Search throughput: policy tests per core-second, rollouts per test, the
share of time spent enumerating, and the speed-up of 2 workers over 1, per
game, all from one run.

    python benchmarks/search.py [GAME ...] [--seconds 90] [--workers 2] [--candidates 30]

1. A search of `--seconds` with `--workers` forked workers: tests per
   core-second (tests / (workers x wall seconds)), tests per CPU-second
   (the workers' own CPU time, which other load on a shared machine cannot
   inflate), rollouts per test, frames
   simulated, where the workers' time went (rollouts, compiling, idle) and the
   master's enumeration time (enumeration + antipatterns + static filter)
   against all the search's compute.
2. The first `--candidates` candidates searched to the end with 1 worker and
   with 2: the same programs, so the ratio of wall times is the speed-up
   (and both must find the same best). On a machine shared with other
   work the wall-clock ratio says more about the other load than about the
   search, so the speed-up is also estimated as if each worker had a core:
   from the workers' CPU time and their idle time waiting for work.

The anchor is the paper's laptop: about 1.99e6 policy tests per game in 20
minutes on 12 cores, some 138 tests per core-second; its enumeration took
0.8% of the agentic-sketching time (against 8.2% for testing), and search
averaged 1.07 rollouts per test.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid.factory import game_from_source  # noqa: E402
from beyond_grid.registry import load_game_spec  # noqa: E402
from synth.search import SearchConfig, search  # noqa: E402

PAPER_TESTS_PER_CORE_S = 1.99e6 / (20 * 60 * 12)
PAPER_ROLLOUTS_PER_TEST = 1.07
PAPER_ENUM_SHARE = 0.8 / (0.8 + 8.2)     # enumeration against enumeration + testing


def budget_run(spec, seconds: float, workers: int) -> dict:
    name = spec.name
    t0 = time.perf_counter()
    res = search(spec, SearchConfig(minutes=seconds / 60.0, workers=workers, heldout=False,
                                    snapshot_every=1e9), game_factory=game_from_source)
    wall = time.perf_counter() - t0
    c = res.counters
    busy = c["sim_s"] + c["compile_s"]
    core_s = workers * res.elapsed
    enum = c["enum_s"] + c["filter_s"]
    return {
        "game": name, "wall": wall, "elapsed": res.elapsed, "tested": c["tested"],
        "tests_per_core_s": c["tested"] / core_s, "rollouts": c["rollouts"],
        "tests_per_cpu_s": c["tested"] / max(1e-9, c["cpu_s"] + enum),
        "load": os.getloadavg()[0],
        "rollouts_per_test": c["rollouts"] / max(1, c["tested"]), "frames": c["frames"],
        "frames_per_core_s": c["frames"] / max(1e-9, c["sim_s"]),
        "rollout_ms": 1000 * c["sim_s"] / max(1, c["rollouts"]),
        "sim_share": c["sim_s"] / core_s, "compile_share": c["compile_s"] / core_s,
        "idle_share": max(0.0, 1 - busy / core_s),
        "enum_s": enum, "enum_share": enum / (enum + busy), "wasted": c["wasted"],
        "size": res.size, "best": res.best.score if res.best else None,
        "program": res.best.program if res.best else None,
    }


def speedup(spec, candidates: int) -> dict:
    out = {}
    loads = []
    for w in (1, 2):
        loads.append(os.getloadavg()[0])
        t0 = time.perf_counter()
        res = search(spec, SearchConfig(max_candidates=candidates, workers=w, heldout=False,
                                        snapshot_every=1e9), game_factory=game_from_source)
        out[w] = (time.perf_counter() - t0, res)
    (t1, r1), (t2, r2) = out[1], out[2]
    same = (r1.best.program, r1.best.score) == (r2.best.program, r2.best.score)
    cpu1 = r1.counters["cpu_s"] / max(1, r1.counters["rollouts"])
    cpu2 = r2.counters["cpu_s"] / max(1, r2.counters["rollouts"])
    # what each run would take with a core to each worker: every worker is
    # then computing (its CPU time) or waiting for work (its idle time)
    d1 = r1.counters["cpu_s"] + r1.counters["wait_s"]
    d2 = (r2.counters["cpu_s"] + r2.counters["wait_s"]) / 2
    return {"t1": t1, "t2": t2, "speedup": t1 / t2, "same": same, "sp_rollouts": r1.counters["rollouts"],
            "sp_loads": loads, "cpu_per_rollout": (cpu1, cpu2), "dedicated_speedup": d1 / d2,
            "sp_tested": r1.counters["tested"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("games", nargs="*", default=["Chase", "Pathfinding", "ButtonCheese"])
    ap.add_argument("--seconds", type=float, default=90.0, help="search budget per game (default 90)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="workers for the budget run (default: one per core)")
    ap.add_argument("--candidates", type=int, default=30,
                    help="candidates in the 1-vs-2-worker comparison (default 30)")
    args = ap.parse_args(argv)
    print(f"search benchmark: {args.seconds:g} s per game on {args.workers} worker(s); "
          f"{os.cpu_count()} cores here", flush=True)
    rows = []
    for name in args.games:
        spec = load_game_spec(name)
        r = budget_run(spec, args.seconds, args.workers)
        s = speedup(spec, args.candidates)
        r.update(s)
        rows.append(r)
        print(f"\n{name}: {r['tested']} tests in {r['elapsed']:.1f} s, reached size {r['size']}, "
              f"best {'-' if r['best'] is None else format(r['best'], 'g')}: {r['program']}")
        print(f"  tests per core-second  {r['tests_per_core_s']:8.3f}   "
              f"(paper {PAPER_TESTS_PER_CORE_S:.0f}: "
              f"ours / paper = {r['tests_per_core_s'] / PAPER_TESTS_PER_CORE_S:.4f})")
        print(f"  tests per CPU-second   {r['tests_per_cpu_s']:8.3f}   (the workers' own CPU time: "
              f"what other load on the machine cannot inflate; 1-min load average {r['load']:.1f})")
        print(f"  rollouts per test      {r['rollouts_per_test']:8.3f}   "
              f"(paper {PAPER_ROLLOUTS_PER_TEST}; ratio {r['rollouts_per_test'] / PAPER_ROLLOUTS_PER_TEST:.2f}); "
              f"{r['wasted']} rollouts wasted on candidates cut meanwhile")
        print(f"  rollout                {r['rollout_ms']:8.1f} ms   ({r['frames_per_core_s']:.0f} frames per "
              f"core-second; {r['frames']} frames)")
        print(f"  worker time            rollouts {100 * r['sim_share']:.1f}%  compiling "
              f"{100 * r['compile_share']:.3f}%  idle {100 * r['idle_share']:.1f}%")
        print(f"  enumeration share      {100 * r['enum_share']:8.3f}%  ({r['enum_s']:.3f} s; "
              f"paper {100 * PAPER_ENUM_SHARE:.1f}% of enumeration + testing, 0.8% of all its time)")
        print(f"  2 workers vs 1         {r['dedicated_speedup']:8.2f}x   estimated with a core per worker "
              f"(CPU + idle time of the workers); measured wall-clock {r['speedup']:.2f}x")
        print(f"                                   ({r['sp_tested']} candidates, {r['sp_rollouts']} rollouts: "
              f"{r['t1']:.1f} s vs {r['t2']:.1f} s; same best: {'yes' if r['same'] else 'NO'}; "
              f"CPU per rollout {1000 * r['cpu_per_rollout'][0]:.0f} vs {1000 * r['cpu_per_rollout'][1]:.0f} ms; "
              f"load before each {r['sp_loads'][0]:.1f}, {r['sp_loads'][1]:.1f})", flush=True)
    print("\nsummary")
    print(f"{'game':14s} {'tests/core-s':>12s} {'tests/CPU-s':>11s} {'vs paper':>9s} {'rollouts/test':>13s} "
          f"{'ms/rollout':>10s} {'enum %':>8s} {'2w/1w':>6s} {'wall':>5s}")
    for r in rows:
        print(f"{r['game']:14s} {r['tests_per_core_s']:12.3f} {r['tests_per_cpu_s']:11.3f} "
              f"{r['tests_per_core_s'] / PAPER_TESTS_PER_CORE_S:9.4f} "
              f"{r['rollouts_per_test']:13.3f} {r['rollout_ms']:10.1f} {100 * r['enum_share']:8.3f} "
              f"{r['dedicated_speedup']:6.2f} {r['speedup']:5.2f}")
    return 0 if all(r["same"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
