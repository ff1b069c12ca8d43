"""Frames per second of each game's reference policy, and where the time goes:
inside pybullet's physics step and ray casts (the floor), inside pybullet's
other calls (reading and setting body state), and in Python (game logic and
DSL evaluation), all measured in the same run.

    python benchmarks/rollout.py [GAME ...] [--seeds 2] [--frames 3600]

Target: Python's own share at most pybullet's, i.e. the whole frame at most
twice the physics-and-ray floor (`total/floor` <= 2).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid import game as game_mod  # noqa: E402
from beyond_grid import world as world_mod  # noqa: E402
from beyond_grid.game import Game  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402

FLOOR_CALLS = ("stepSimulation", "rayTestBatch")


class TimedPybullet:
    """pybullet with a stopwatch on every call the engine makes."""

    def __init__(self, pb):
        self._pb = pb
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def __getattr__(self, name):
        target = getattr(self._pb, name)
        if not callable(target):
            return target
        seconds, calls = self.seconds, self.calls
        clock = time.perf_counter

        def timed(*args, **kw):
            t0 = clock()
            try:
                return target(*args, **kw)
            finally:
                seconds[name] = seconds.get(name, 0.0) + clock() - t0
                calls[name] = calls.get(name, 0) + 1
        return timed

    def reset(self):
        self.seconds.clear()
        self.calls.clear()


def measure(name: str, seeds: list[int], frames: int | None) -> dict:
    spec = load_game_spec(name)
    game = Game(spec)
    policy = game.compile(spec.reference)
    for s in seeds:                      # build the worlds outside the timing
        game.world(s)

    def episode(s):
        ep = game.episode(s, policy)
        if frames is not None:
            ep.frames_limit = min(frames, ep.frames_limit)
        return ep
    # total time: an untimed run; the time inside pybullet: a run of the same
    # rollouts (deterministic) with a stopwatch on every pybullet call
    total = 0.0
    n = 0
    for s in seeds:
        ep = episode(s)
        t0 = time.perf_counter()
        ep.run()
        total += time.perf_counter() - t0
        n += ep.frame
    timed = TimedPybullet(world_mod.pb)
    modules = [world_mod, game_mod]
    for m in modules:
        m.pb = timed
    try:
        for s in seeds:
            episode(s).run()
    finally:
        for m in modules:
            m.pb = timed._pb
    floor = sum(timed.seconds.get(c, 0.0) for c in FLOOR_CALLS)
    other = sum(v for k, v in timed.seconds.items() if k not in FLOOR_CALLS)
    python = total - floor - other
    return {"game": spec.name, "frames": n, "fps": n / total, "us_frame": 1e6 * total / n,
            "step_us": 1e6 * timed.seconds.get("stepSimulation", 0.0) / n,
            "ray_us": 1e6 * timed.seconds.get("rayTestBatch", 0.0) / n,
            "other_pb_us": 1e6 * other / n, "python_us": 1e6 * python / n,
            "ray_calls": timed.calls.get("rayTestBatch", 0) / n,
            "ratio": total / floor if floor else float("inf")}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games (default: all)")
    ap.add_argument("--seeds", type=int, default=2, help="evaluation seeds per game (default 2)")
    ap.add_argument("--frames", type=int, default=None, help="cap each rollout at this many frames")
    args = ap.parse_args(argv)
    names = args.games or game_names()
    print(f"{'game':18s} {'fps':>7s} {'us/frame':>9s} {'step':>7s} {'rays':>7s} {'pb other':>8s} "
          f"{'python':>7s} {'calls/f':>7s} {'total/floor':>11s}")
    worst = 0.0
    for name in names:
        r = measure(name, list(range(1, args.seeds + 1)), args.frames)
        worst = max(worst, r["ratio"])
        print(f"{r['game']:18s} {r['fps']:7.0f} {r['us_frame']:9.1f} {r['step_us']:7.1f} {r['ray_us']:7.1f} "
              f"{r['other_pb_us']:8.1f} {r['python_us']:7.1f} {r['ray_calls']:7.2f} {r['ratio']:11.2f}", flush=True)
    print(f"worst total/floor {worst:.2f} (target <= 2: {'met' if worst <= 2 else 'MISSED'})")


if __name__ == "__main__":
    main()
