"""What each lever of search throughput is worth, per game, in one run.

    python benchmarks/levers.py [GAME ...|all] [--candidates 8] [--json FILE]

Per game, the first `--candidates` candidates of the search (the game's own
grammar, antipatterns and seeds; the baseline's scores as the first
threshold, as in a real search) scored serially in this process without the
memo, twice: seeds hardest first (the original's learned order) and in
fixed order. Printed per game:

* rollouts per test: learned order, fixed order, and every seed (what a
  search without early termination runs: the seed count, exactly);
* frames per rollout and microseconds per frame, split into the player's
  policy (its program and its sensors), the NPCs (every other template's
  script, sensors, onFrame, onCollision, onUse, and the game's onFrame) and
  the engine's own per-frame work (movement, contacts, physics, bookkeeping:
  the rest);
* settled: the share of frames played after the world stopped changing
  (`Sim.settled`: the state after a frame bit for bit the state before it,
  no random draw in it): what Episode.run's jump skips;
* needed: the microseconds per frame at which these rollouts would give the
  paper's laptop's 138 tests per core-second (1e6 / (138 x frames per
  test)), and how far today's frame is from it.

The shares come from timers around each compiled program (a little
overhead of their own, the same for every part); read them as shares.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.search import baseline_scores, run_config  # noqa: E402
from beyond_grid.engine import Episode  # noqa: E402
from beyond_grid.engines import game_from_source  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402
from synth.search import search  # noqa: E402

PAPER_TESTS_PER_CORE_S = 1.99e6 / (20 * 60 * 12)


class Clock:
    def __init__(self):
        self.t = {"policy": 0.0, "npc": 0.0}
        self.frames = 0
        self.settled = 0
        self.wall = 0.0

    def timed(self, fn, part):
        if fn is None:
            return None
        t = self.t
        pc = time.perf_counter

        def run(*a):
            t0 = pc()
            try:
                return fn(*a)
            finally:
                t[part] += pc() - t0
        # a timed DSL program still reads no frame count (Sim.settled asks)
        run.frame_blind = hasattr(fn, "source") or getattr(fn, "frame_blind", False)  # type: ignore[attr-defined]
        return run


def timed_factory(clock: Clock):
    """The engine's game factory, its programs under the clock and its
    episodes watched for a settled world."""
    def make(source, file):
        game = game_from_source(source, file, engine="pybullet")   # the reference engine's levers
        player = game.player_index
        for t in game.T:
            part = "policy" if t.index == player else "npc"
            t.sensors = [(slot, clock.timed(fn, part)) for slot, fn in t.sensors]
            if t.index != player:
                t.script = clock.timed(t.script, "npc")
            for k in ("on_frame", "on_collision", "on_use"):
                setattr(t, k, clock.timed(getattr(t, k), "npc"))
        game.on_frame = clock.timed(game.on_frame, "npc")
        compile_ = game.compile

        def compile_timed(program, origin="policy"):
            pol = compile_(program, origin)
            pol.fn = clock.timed(pol.fn, "policy")
            return pol
        game.compile = compile_timed

        def episode(seed, policy=None, trace=None, frames=None):
            ep = Episode(game, game.initial_state(seed), game._policy(policy), trace, frames)
            ep.run = lambda stop=None: _watched(ep, clock)
            return ep
        game.episode = episode
        return game
    return make


def _watched(ep: Episode, clock: Clock) -> float:
    """Episode.run playing every frame, counting those after the world
    settled (Sim.settled: what Episode.run now jumps over)."""
    sim, s, limit = ep.sim, ep.sim.state, ep.frames_limit
    settled_at = None
    pc = time.perf_counter
    f0 = s.frame
    while not ep._done and s.frame < limit:
        t0 = pc()
        sim.step()
        if sim.died:
            sim.died = False
            ep._done = sim.player_count() == 0
        clock.wall += pc() - t0         # the frame, not the watching
        if settled_at is None and not ep._done and sim.settled():
            settled_at = s.frame
    clock.frames += s.frame - f0
    if settled_at is not None:
        clock.settled += s.frame - settled_at
    return s.score


def measure(name: str, candidates: int) -> dict:
    spec = load_game_spec(name)
    known, _ = baseline_scores(spec, 0)
    row: dict = {"game": spec.name, "seeds": len(spec.seeds)}
    for order in ("learned", "fixed"):
        clock = Clock()
        res = search(spec, run_config(known, max_candidates=candidates, workers=0, memo_mb=0.0, seed_order=order),
                     game_factory=timed_factory(clock))
        c = res.counters
        tested = max(1, c["tested"])
        row[order] = {"tested": c["tested"], "rollouts_per_test": c["rollouts"] / tested,
                      "frames_per_rollout": clock.frames / max(1, c["rollouts"]),
                      "us_per_frame": 1e6 * clock.wall / max(1, clock.frames),
                      "policy_share": clock.t["policy"] / max(1e-9, clock.wall),
                      "npc_share": clock.t["npc"] / max(1e-9, clock.wall),
                      "settled_share": clock.settled / max(1, clock.frames)}
    r = row["learned"]
    frames_per_test = r["rollouts_per_test"] * r["frames_per_rollout"]
    row["needed_us_per_frame"] = 1e6 / (PAPER_TESTS_PER_CORE_S * max(1.0, frames_per_test))
    row["frame_over_needed"] = r["us_per_frame"] / row["needed_us_per_frame"]
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("games", nargs="*", default=["all"], help="game names, or all (default)")
    ap.add_argument("--candidates", type=int, default=8, help="candidates per game and order (default 8)")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    games = game_names() if args.games == ["all"] else args.games
    print(f"{'game':16s} {'tests':>5s} {'roll/test':>9s} {'fixed':>6s} {'all':>4s} {'frames/roll':>11s} "
          f"{'us/frame':>8s} {'policy':>6s} {'NPC':>5s} {'engine':>6s} {'settled':>7s} {'needed':>7s} {'x over':>7s}",
          flush=True)
    rows = []
    for name in games:
        row = measure(name, args.candidates)
        rows.append(row)
        r, f = row["learned"], row["fixed"]
        print(f"{row['game']:16s} {r['tested']:5d} {r['rollouts_per_test']:9.2f} {f['rollouts_per_test']:6.2f} "
              f"{row['seeds']:4d} {r['frames_per_rollout']:11.0f} {r['us_per_frame']:8.1f} "
              f"{100 * r['policy_share']:5.0f}% {100 * r['npc_share']:4.0f}% "
              f"{100 * (1 - r['policy_share'] - r['npc_share']):5.0f}% {100 * r['settled_share']:6.1f}% "
              f"{row['needed_us_per_frame']:7.2f} {row['frame_over_needed']:7.0f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
