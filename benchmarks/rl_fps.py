"""Simulator frames per second (per core) of the RL VecEnvs, against the
paper's PPO throughput: 1e8 frames in 140 minutes (about 11,900 frames/s
overall), measured in the same run.

    python benchmarks/rl_fps.py [GAME ...] [--envs 4] [--steps 400] [--workers 2] [--frames 600]

Per game (MouseCats by default): the engine alone (the game's file policy,
one process: the ceiling every env pays for), `BatchedVecEnv` (every
episode in this process), `ShardedVecEnv` (forked workers, each a batched
env over its share) and SB3's `SubprocVecEnv` (fork, one process an
episode), all stepping `--envs` episodes `--steps` times with random
masked actions (episodes capped at `--frames` so that resets are counted
too). Printed: frames/s overall and per core used (the batched env uses 1,
the others min(workers or envs, CPUs)), and the hours 1e8 frames would take
at that rate on this machine. No PPO update is timed: this is the
simulator side only.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

PAPER_FRAMES = 1e8
PAPER_SECONDS = 140 * 60


def engine_fps(game: str, frames: int, seeds: int = 3) -> float:
    from beyond_grid.envs.core import get_game
    g = get_game(game)
    g.episode(g.spec.seeds[0], None, frames=5).run()      # warm: levels, pybullet client
    n = 0
    t = time.perf_counter()
    for s in g.spec.seeds[:seeds]:
        ep = g.episode(s, None, frames=frames)
        ep.run()
        n += ep.frame
    return n / (time.perf_counter() - t)


def vec_fps(venv, steps: int, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    mask = np.stack(venv.env_method("action_masks"))
    allowed = [np.flatnonzero(m) for m in mask]
    venv.reset()
    venv.step(np.zeros(venv.num_envs, dtype=np.int64))   # warm
    t = time.perf_counter()
    for _ in range(steps):
        acts = np.array([rng.choice(a) for a in allowed])
        venv.step(acts)
    dt = time.perf_counter() - t
    venv.close()
    skip = venv.get_attr("frame_skip")[0] if hasattr(venv, "envs") else 1
    return steps * venv.num_envs * skip / dt


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("games", nargs="*", default=["MouseCats"])
    p.add_argument("--envs", type=int, default=4)
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--workers", type=int, default=None, help="sharded workers (default: CPUs)")
    p.add_argument("--frames", type=int, default=600, help="episode cap (resets included)")
    args = p.parse_args(argv)
    from beyond_grid.envs.vec import make_vec_env
    cpus = os.cpu_count() or 1
    workers = args.workers or cpus
    target = PAPER_FRAMES / PAPER_SECONDS
    print(f"paper: 1e8 frames in 140 min = {target:,.0f} frames/s overall; this machine: {cpus} CPUs")
    print(f"{'game':<18}{'kind':<10}{'cores':>6}{'frames/s':>11}{'per core':>11}{'h per 1e8':>11}"
          f"{'vs paper':>10}")
    for game in args.games:
        rows = [("engine", 1, engine_fps(game, args.frames))]
        kw = {"frames": args.frames}
        rows.append(("batched", 1, vec_fps(make_vec_env(game, args.envs, "batched", seed=1, **kw),
                                           args.steps)))
        rows.append(("sharded", min(workers, args.envs, cpus),
                     vec_fps(make_vec_env(game, args.envs, "sharded", workers=workers, seed=1, **kw),
                             args.steps)))
        rows.append(("subproc", min(args.envs, cpus),
                     vec_fps(make_vec_env(game, args.envs, "subproc", seed=1, **kw), args.steps)))
        for kind, cores, fps in rows:
            print(f"{game:<18}{kind:<10}{cores:>6}{fps:>11,.0f}{fps / cores:>11,.0f}"
                  f"{PAPER_FRAMES / fps / 3600:>11.1f}{fps / target:>9.2f}x", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
