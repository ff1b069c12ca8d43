"""Gymnasium env frames per second on one core, native engine against the reference, per game.

    python benchmarks/env_engines.py [GAME ...] [--steps 2000] [--frames 600] [--repeats 2] [--json F]

Per game (all 14 by default): one `BeyondGridEnv` per engine (pybullet, the
reference, and native), each stepped `--steps` times with the same random
masked actions and the same seeds (episodes capped at `--frames` frames,
so resets are counted too), in this one process: frames per second,
observations included (the best of `--repeats`). The two envs give the
same observations, rewards and ends bit for bit (tests/test_envs_native.py).
Printed per game: frames/s for each engine and the ratio; then the
harmonic means and their ratio against the native-engine issue's goal
(>= 10x the reference).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import beyond_grid.envs as E  # noqa: E402
from beyond_grid.envs.core import BeyondGridEnv  # noqa: E402
from beyond_grid.native.game import ensure_compiled  # noqa: E402

GOAL = 10.0


def frames_per_second(env, actions, seeds, repeats: int) -> float:
    env.reset(seed=seeds[0])
    env.step(int(actions[0]))              # warm: the level, the world, the native view
    best = 0.0
    for _ in range(repeats):
        k = 0
        env.reset(seed=seeds[0])
        t0 = time.perf_counter()
        frames = 0
        for a in actions:
            _, _, te, tr, info = env.step(int(a))
            if te or tr:
                frames += info["frame"]
                k += 1
                env.reset(seed=seeds[k % len(seeds)])
        frames += env.ep.frame
        best = max(best, frames / (time.perf_counter() - t0))
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games (default: all 14)")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--json", default=None, help="also write the rows here")
    a = ap.parse_args(argv)
    ensure_compiled()
    print(f"{'game':18s} {'reference f/s':>14s} {'native f/s':>11s} {'ratio':>7s}")
    rows = []
    for name in a.games or E.game_list():
        rng = np.random.default_rng(0)
        ref = BeyondGridEnv(name, frames=a.frames, engine="pybullet")
        nat = BeyondGridEnv(name, frames=a.frames, engine="native")
        actions = rng.choice(np.flatnonzero(ref.action_masks()), size=a.steps)
        seeds = [int(s) for s in rng.integers(0, 1000, size=64)]
        r = frames_per_second(ref, actions, seeds, a.repeats)
        n = frames_per_second(nat, actions, seeds, a.repeats)
        rows.append({"game": name, "reference_fps": r, "native_fps": n, "ratio": n / r})
        print(f"{name:18s} {r:14.0f} {n:11.0f} {n / r:6.1f}x", flush=True)
        ref.close()
        nat.close()
    hr = statistics.harmonic_mean(row["reference_fps"] for row in rows)
    hn = statistics.harmonic_mean(row["native_fps"] for row in rows)
    print(f"harmonic mean frames/s: reference {hr:.0f}, native {hn:.0f} ({hn / hr:.1f}x); "
          f"goal: >= {GOAL:.0f}x: {'met' if hn / hr >= GOAL else 'not met'}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
