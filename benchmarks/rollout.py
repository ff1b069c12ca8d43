"""Microseconds per frame of each game's reference policy, against the time
the same frames spend inside pybullet's ray calls, measured in the same run.

    python benchmarks/rollout.py [GAME ...] [--seeds 2] [--frames N] [--repeats 1] [--profile [K]]

Per game (all 14 by default), `spec.policies["reference"]` plays the first
`--seeds` evaluation seeds (`spec.seeds`), each rollout capped at `--frames`
(default: the game's own length). Every rollout runs twice: once untimed
inside (the total), once with a stopwatch on `rayTestBatch`, the one pybullet
call through which `beyond_grid.world` casts every ray (rollouts are
deterministic, so both runs simulate the same frames; the scores are
checked equal). With `--repeats R` the two runs alternate R times and the
fastest of each counts (against other load on a shared machine). Printed
per game: us per frame, ray us per frame and its share, the rest (Python,
"py us/f"), rays and ray calls per frame, and total / ray time.

The goal (the engine's issue): in every game that casts rays, the whole
frame within 1.5x the time of its own ray calls (`total/ray <= 1.5`); in a
game that casts none, under 20 us a frame. `met` / `MISSED` per game.

`--profile [K]` adds a third run under cProfile per game and prints where
the Python time goes: the phases of a frame (cumulative time of the engine's
step parts and of the compiled programs by role) and the K functions with
the most own time (default 12). cProfile slows Python calls several-fold,
so read its numbers as shares, not as absolute costs.
"""
from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from beyond_grid import world as world_mod  # noqa: E402
from beyond_grid.engine import Game  # noqa: E402 - the reference engine, whose internals this measures
from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402

RAY_GOAL = 1.5          # total / ray time, in games that cast rays
NO_RAY_GOAL_US = 20.0   # us a frame, in games that cast none


class RayClock:
    """The pybullet module, with a stopwatch and counters on rayTestBatch
    (everything else passes through untouched)."""

    def __init__(self, pb):
        self._pb = pb
        self.seconds = 0.0
        self.calls = 0
        self.rays = 0

    def __getattr__(self, name):
        return getattr(self._pb, name)

    def rayTestBatch(self, *args, **kw):  # noqa: N802 (pybullet's name)
        clock = time.perf_counter
        t0 = clock()
        out = self._pb.rayTestBatch(*args, **kw)
        self.seconds += clock() - t0
        self.calls += 1
        self.rays += len(args[0]) if args else len(kw.get("rayFromPositions", ()))
        return out


class ray_clock:
    """Context manager: every ray beyond_grid.world casts goes through a RayClock."""

    def __enter__(self) -> RayClock:
        pb = world_mod.pybullet()
        self._saved = world_mod._pb
        self.clock = RayClock(pb)
        world_mod._pb = self.clock
        return self.clock

    def __exit__(self, *exc):
        world_mod._pb = self._saved
        return False


def _warm(game: Game, seeds) -> None:
    """Build levels, worlds, initial states and every radius's wall mesh
    outside the timings (the meshes are otherwise built on the first ray)."""
    for s in seeds:
        game.initial_state(s)
        w = game.world(s)
        ensure = getattr(w, "_ensure_body", None)
        if ensure is not None and w.any_solid:
            for r in game.radii:
                ensure(float(r))


def close_quietly(game: Game) -> None:
    """Game.close without pybullet's warnings about removing shared shapes."""
    with world_mod.quiet_stdout():
        game.close()


def _episodes(game, policy, seeds, frames):
    return [game.episode(s, policy, frames=frames) for s in seeds]


def measure(name: str, n_seeds: int, frames: int | None, profile: int = 0, repeats: int = 1) -> dict:
    spec = load_game_spec(name)
    game = load_game(spec, engine="pybullet")   # its internals are what this measures
    policy = game.compile(spec.policies["reference"], origin=f"{spec.file}:policies.reference")
    seeds = list(spec.seeds[:n_seeds])
    cap = spec.frames if frames is None else min(frames, spec.frames)
    _warm(game, seeds)
    total = ray = math.inf
    for _ in range(repeats):            # alternate the two runs; the fastest of each counts
        # 1. the total: untimed inside
        t = 0.0
        n = 0
        scores = []
        for ep in _episodes(game, policy, seeds, cap):
            t0 = time.perf_counter()
            scores.append(ep.run())
            t += time.perf_counter() - t0
            n += ep.frame
        total = min(total, t)
        # 2. the same rollouts with the stopwatch on rayTestBatch
        ray_n = 0
        ray_scores = []
        with ray_clock() as rc:
            for ep in _episodes(game, policy, seeds, cap):
                ray_scores.append(ep.run())
                ray_n += ep.frame
        if ray_scores != scores or ray_n != n:
            raise RuntimeError(f"{spec.name}: the timed run differs from the untimed one "
                               f"({scores} in {n} frames against {ray_scores} in {ray_n})")
        ray = min(ray, rc.seconds)
    out = {"game": spec.name, "frames": n, "score": sum(scores) / len(scores),
           "us": 1e6 * total / n, "ray_us": 1e6 * ray / n,
           "rays": rc.rays / n, "calls": rc.calls / n,
           "ratio": total / ray if ray else math.inf}
    if profile:
        out["profile"] = _profile(game, policy, seeds, cap, profile)
    close_quietly(game)
    return out


# --- the profile ----------------------------------------------------------------------------

# engine parts of a frame, by the function's name in beyond_grid/engine.py (cumulative time)
PHASES = (("Sim.step (whole frame)", "step"), ("  sensors + actions (_act)", "_act"),
          ("    movement (_move)", "_move"), ("  flight (_physics)", "_physics"),
          ("  contacts (_contacts)", "_contacts"), ("  held items (_follow)", "_follow"),
          ("  destroys (_destroys)", "_destroys"), ("  flush", "flush"))


def _roles(game: Game, policy) -> dict:
    """Compiled programs' code objects -> their role (policy, sensor, script, ...)."""
    roles = {}

    def add(fn, role):
        code = getattr(fn, "__code__", None)
        if code is not None:
            roles.setdefault((code.co_filename, code.co_firstlineno, code.co_name), role)

    add(policy.fn, "player policy")
    for t in game.T:
        for _slot, fn in t.sensors:
            add(fn, f"{t.name} sensors")
        for _slot, fn in t.lets:
            add(fn, f"{t.name} lets")
        add(t.script, f"{t.name} script")
        add(t.on_collision, f"{t.name} onCollision")
        add(t.on_use, f"{t.name} onUse")
        add(t.on_frame, f"{t.name} onFrame")
    add(game.on_frame, "game onFrame")
    return roles


def _profile(game, policy, seeds, cap, top) -> dict:
    prof = cProfile.Profile()
    eps = _episodes(game, policy, seeds, cap)
    prof.enable()
    for ep in eps:
        ep.run()
    prof.disable()
    n = sum(ep.frame for ep in eps)
    st = pstats.Stats(prof).stats      # (file, line, name) -> (cc, ncalls, tottime, cumtime, callers)
    engine = str(Path(sys.modules[Game.__module__].__file__))
    whole = sum(v[3] for k, v in st.items() if k[0] == engine and k[2] == "run")
    whole = whole or sum(v[2] for v in st.values())
    rays = sum(v[2] for k, v in st.items() if k[0] == "~" and "rayTestBatch" in k[2])
    phases = []
    for label, fname in PHASES:
        cum = sum(v[3] for k, v in st.items() if k[0] == engine and k[2] == fname)
        if cum:
            phases.append((label, 1e6 * cum / n))
    roles = _roles(game, policy)
    by_role: dict[str, float] = {}
    for k, v in st.items():
        r = roles.get(k)
        if r is not None:
            by_role[r] = by_role.get(r, 0.0) + v[3]
    for r, cum in sorted(by_role.items(), key=lambda kv: -kv[1]):
        phases.append((f"program: {r}", 1e6 * cum / n))
    hot = []
    for k, v in sorted(st.items(), key=lambda kv: -kv[1][2])[:top]:
        hot.append((_where(k), v[1] / n, 1e6 * v[2] / n, 1e6 * v[3] / n, v[2] / whole))
    return {"us": 1e6 * whole / n, "ray_us": 1e6 * rays / n, "phases": phases, "hot": hot}


def _where(key) -> str:
    file, line, name = key
    if file == "~":
        return name                                  # a builtin: "<method 'x' of ...>"
    p = Path(file)
    if file.startswith("<"):
        return f"{name} {file[:48]}"
    parts = p.parts
    short = "/".join(parts[-2:]) if len(parts) > 1 else file
    return f"{short}:{line}({name})"


def _print_profile(r: dict) -> None:
    p = r["profile"]
    print(f"  -- {r['game']}: profiled {p['us']:.1f} us/frame ({p['ray_us']:.1f} in rayTestBatch)")
    print(f"  {'phase (cumulative; programs by role, inside the phases)':58s} {'us/frame':>9s} {'share':>6s}")
    for label, us in p["phases"]:
        print(f"  {label:58s} {us:9.1f} {us / p['us']:6.1%}")
    print(f"  {'hot spots (own time)':68s} {'calls/f':>8s} {'own us/f':>9s} {'cum us/f':>9s} {'own':>6s}")
    for where, calls, own, cum, share in p["hot"]:
        print(f"  {where[:68]:68s} {calls:8.1f} {own:9.1f} {cum:9.1f} {share:6.1%}")
    print(flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games (default: all 14)")
    ap.add_argument("--seeds", type=int, default=2, help="evaluation seeds per game (default 2)")
    ap.add_argument("--frames", type=int, default=None, help="cap each rollout at this many frames")
    ap.add_argument("--repeats", type=int, default=1,
                    help="run both passes this many times, the fastest of each counting (default 1)")
    ap.add_argument("--profile", type=int, nargs="?", const=12, default=0, metavar="K",
                    help="also profile each game: phases and the K functions with most own time")
    args = ap.parse_args(argv)
    names = args.games or game_names()
    head = (f"{'game':18s} {'frames':>7s} {'score':>8s} {'us/frame':>9s} {'ray us/f':>9s} {'ray %':>6s} "
            f"{'py us/f':>8s} {'rays/f':>7s} {'calls/f':>7s} {'total/ray':>9s}  goal")
    print(head)
    rows = []
    for name in names:
        r = measure(name, args.seeds, args.frames, args.profile, args.repeats)
        rows.append(r)
        if r["calls"] > 0:
            ok = r["ratio"] <= RAY_GOAL
            goal = f"total/ray <= {RAY_GOAL}: {'met' if ok else 'MISSED'}"
        else:
            ok = r["us"] < NO_RAY_GOAL_US
            goal = f"no rays, < {NO_RAY_GOAL_US:.0f} us: {'met' if ok else 'MISSED'}"
        r["met"] = ok
        share = r["ray_us"] / r["us"] if r["us"] else 0.0
        ratio = f"{r['ratio']:9.2f}" if math.isfinite(r["ratio"]) else f"{'-':>9s}"
        print(f"{r['game']:18s} {r['frames']:7d} {r['score']:8.1f} {r['us']:9.1f} {r['ray_us']:9.1f} "
              f"{share:6.1%} {r['us'] - r['ray_us']:8.1f} {r['rays']:7.1f} {r['calls']:7.2f} {ratio}  {goal}",
              flush=True)
        if args.profile:
            _print_profile(r)
    met = sum(r["met"] for r in rows)
    print(f"goal met in {met} of {len(rows)} games"
          + ("" if met == len(rows) else ": missed in " + ", ".join(r["game"] for r in rows if not r["met"])))


if __name__ == "__main__":
    main()
